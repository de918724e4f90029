#include "identify/compare/ranking.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace identify {
namespace {

RankingCandidate Candidate(const std::string& label, int parameters, std::vector<double> cut_loss, double misfit,
                           double bic, bool identifiable = true) {
  RankingCandidate c;
  c.label = label;
  c.parameters = parameters;
  c.ok = true;
  c.misfit = misfit;
  c.heldout_misfit = misfit * 1.1;
  c.heldout_cut_loss = std::move(cut_loss);
  double s = 0;
  for (double l : c.heldout_cut_loss) s += std::log(l);
  c.heldout_loss = std::exp(s / c.heldout_cut_loss.size());
  c.bic = bic;
  c.identifiable = identifiable;
  if (!identifiable) c.not_identifiable = {"k_extra"};
  return c;
}

std::vector<std::string> Order(const Ranking& r, const std::vector<RankingCandidate>& c) {
  std::vector<std::string> out;
  for (const auto& m : r.order) out.push_back(c[static_cast<size_t>(m.index)].label);
  return out;
}

// The droop_rein situation: the right chain, a reduction that predicts much worse, an extension
// that fits a hair better and predicts as well but whose extra stiffness is undetermined.
TEST(Ranking, KeepsTheRightChainOverAReductionAndANonIdentifiableExtension) {
  const std::vector<RankingCandidate> c = {
      Candidate("reduction", 8, {40, 60, 30, 90, 50, 20, 70}, 0.26, 7000),
      Candidate("right", 10, {7.0, 6.5, 8.1, 7.7, 6.2, 7.3, 6.9}, 0.1005, 0),
      Candidate("extension", 12, {6.9, 6.6, 8.0, 7.9, 6.0, 7.4, 6.8}, 0.1004, 12, false),
  };
  const Ranking r = RankModels(c, {});
  ASSERT_TRUE(r.heldout);
  EXPECT_EQ(Order(r, c), (std::vector<std::string>{"right", "extension", "reduction"}));
  EXPECT_EQ(r.order[0].tier, RankTier::kSupported);
  EXPECT_EQ(r.order[1].tier, RankTier::kNotIdentifiable);
  EXPECT_EQ(r.order[2].tier, RankTier::kWorsePrediction);
  EXPECT_LT(r.order[2].vs_best.p_value, 0.001);
  EXPECT_EQ(r.recommendation,
            "Keep right (10 parameters): the simpler reduction fits worse in sample (misfit 26.0 % against 10.1 %) "
            "and predicts the held-out data significantly worse (held-out misfit 28.6 % against 11.1 %; squared errors "
            "6.54 times larger over the 7 cuts, p < 0.001); "
            "and the richer extension fits 0.1 % better in sample but does not predict the held-out data "
            "significantly better (0.997 times the squared errors of right, p = 0.37) and its k_extra is not "
            "identifiable.");
}

// Every chain is accounted for in the sentence: the droop_rein situation with three extensions,
// two not identifiable and one identifiable that loses on BIC only.
TEST(Ranking, TheSentenceSaysWhyEveryOtherChainLoses) {
  const std::vector<RankingCandidate> c = {
      Candidate("reduction", 8, {40, 60, 30, 90, 50, 20, 70}, 0.26, 7000),
      Candidate("right", 10, {7.0, 6.5, 8.1, 7.7, 6.2, 7.3, 6.9}, 0.1005, 0),
      Candidate("twist", 12, {6.9, 6.6, 8.0, 7.9, 6.0, 7.4, 6.8}, 0.1004, 12, false),
      Candidate("rx", 12, {7.1, 6.4, 8.2, 7.6, 6.3, 7.2, 7.0}, 0.1003, 13, false),
      Candidate("z", 12, {7.0, 6.6, 8.0, 7.8, 6.1, 7.3, 7.0}, 0.1005, 15),
  };
  const Ranking r = RankModels(c, {});
  EXPECT_EQ(Order(r, c).front(), "right");
  const std::string& s = r.recommendation;
  EXPECT_NE(s.find("the simpler reduction fits worse in sample (misfit 26.0 % against"), std::string::npos) << s;
  EXPECT_NE(s.find("of the richer chains the best-fitting, rx fits"), std::string::npos) << s;
  EXPECT_NE(s.find("the other richer chains lose too: twist (k_extra is not identifiable), z (BIC higher by 15)"),
            std::string::npos)
      << s;
}

TEST(Ranking, ARicherChainThatPredictsSignificantlyBetterWins) {
  const std::vector<RankingCandidate> c = {
      Candidate("five", 10, {60, 80, 700, 90, 500, 40, 300}, 0.62, 38000),
      Candidate("six", 12, {7, 8, 9, 6, 8, 7, 9}, 0.11, 0),
      Candidate("other six", 12, {50, 90, 600, 80, 450, 60, 200}, 0.57, 37000),
  };
  const Ranking r = RankModels(c, {});
  EXPECT_EQ(Order(r, c), (std::vector<std::string>{"six", "other six", "five"}));
  EXPECT_EQ(r.reference, 1);
  EXPECT_NE(
      r.recommendation.find(
          "Keep six (12 parameters): the simpler five fits worse in sample (misfit 62.0 % against 11.0 %) and predicts "
          "the held-out data significantly worse"),
      std::string::npos)
      << r.recommendation;
  EXPECT_NE(r.recommendation.find("the other 12-parameter other six"), std::string::npos) << r.recommendation;
}

TEST(Ranking, NearTiesGoToTheLowerBic) {
  // Both identifiable, prediction within noise (the cuts disagree on which is better).
  const std::vector<RankingCandidate> c = {
      Candidate("richer", 12, {7, 6, 9, 8, 5, 7, 7}, 0.0999, 14),
      Candidate("simpler", 10, {6, 7, 8, 9, 6, 6, 8}, 0.1000, 0),
  };
  const Ranking r = RankModels(c, {});
  EXPECT_EQ(Order(r, c), (std::vector<std::string>{"simpler", "richer"}));
  EXPECT_EQ(r.order[1].tier, RankTier::kSupported);
  EXPECT_NE(r.recommendation.find("its BIC is higher by 14"), std::string::npos) << r.recommendation;
}

TEST(Ranking, WithoutHeldOutResultsIdentifiabilityThenBic) {
  std::vector<RankingCandidate> c = {
      Candidate("a", 10, {}, 0.10, 5),
      Candidate("b", 12, {}, 0.09, 0, false),
      Candidate("c", 8, {}, 0.20, 50),
  };
  const Ranking r = RankModels(c, {});
  EXPECT_FALSE(r.heldout);
  EXPECT_EQ(Order(r, c), (std::vector<std::string>{"a", "c", "b"}));
}

TEST(Ranking, AChainWithoutEstimateIsLastAndTheWinnerSaysWhatItLacks) {
  std::vector<RankingCandidate> c = {
      Candidate("broken", 10, {1, 1, 1}, 0, 0),
      Candidate("fits", 10, {5, 6, 7}, 0.2, 100, false),
  };
  c[0].ok = false;
  c[1].unpaired_modes = 1;
  const Ranking r = RankModels(c, {});
  EXPECT_EQ(Order(r, c), (std::vector<std::string>{"fits", "broken"}));
  EXPECT_EQ(r.order[1].tier, RankTier::kNoEstimate);
  EXPECT_NE(r.recommendation.find("its own k_extra is not identifiable"), std::string::npos) << r.recommendation;
  EXPECT_NE(r.recommendation.find("cannot produce 1 of the measured modes"), std::string::npos) << r.recommendation;
  std::vector<RankingCandidate> none = {c[0]};
  EXPECT_EQ(RankModels(none, {}).recommendation,
            "No chain gave a physical fit: check the models' bounds and the measurement.");
}

// Each ranked model carries what its verdict says (report/ writes the words): whether it is the
// reference, the parameters it cannot identify, the measured modes it misses.
TEST(Ranking, EachRankedModelCarriesWhatDecidedItsTier) {
  std::vector<RankingCandidate> c = {
      Candidate("reduction", 8, {40, 60, 30, 90, 50, 20, 70}, 0.26, 7000),
      Candidate("right", 10, {7.0, 6.5, 8.1, 7.7, 6.2, 7.3, 6.9}, 0.1005, 0),
      Candidate("extension", 12, {6.9, 6.6, 8.0, 7.9, 6.0, 7.4, 6.8}, 0.1004, 12, false),
      Candidate("broken", 10, {1, 1, 1, 1, 1, 1, 1}, 0, 0),
  };
  c[2].unpaired_modes = 2;
  c[3].ok = false;
  c[3].unpaired_modes = 1;
  const Ranking r = RankModels(c, {});
  ASSERT_EQ(Order(r, c), (std::vector<std::string>{"right", "extension", "reduction", "broken"}));
  // The extension predicts a hair better: it is the reference, and ranks second (not identifiable).
  EXPECT_FALSE(r.order[0].reference);
  EXPECT_TRUE(r.order[0].not_identifiable.empty());
  EXPECT_TRUE(r.order[1].reference);
  EXPECT_EQ(r.order[1].index, r.reference);
  EXPECT_EQ(r.order[1].not_identifiable, (std::vector<std::string>{"k_extra"}));
  EXPECT_EQ(r.order[1].unpaired_modes, 2);
  EXPECT_EQ(r.order[2].tier, RankTier::kWorsePrediction);
  EXPECT_GT(r.order[2].vs_best.ratio, 1.0);
  EXPECT_EQ(r.order[3].tier, RankTier::kNoEstimate);
  EXPECT_EQ(r.order[3].unpaired_modes, 0);  // no estimate: nothing it misses is known
}

TEST(Ranking, TheSignificanceLevelDecides) {
  const std::vector<RankingCandidate> c = {
      Candidate("a", 10, {5, 5.5, 6, 5.2, 5.8}, 0.1, 0),
      Candidate("b", 10, {5.5, 5.6, 6.9, 5.1, 6.4}, 0.1, 1),
  };
  RankingOptions strict, loose;
  strict.alpha = 0.001;
  loose.alpha = 0.2;
  EXPECT_EQ(RankModels(c, strict).order[1].tier, RankTier::kSupported);
  EXPECT_EQ(RankModels(c, loose).order[1].tier, RankTier::kWorsePrediction);
}

}  // namespace
}  // namespace identify
