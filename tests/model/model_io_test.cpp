#include "identify/model/model_io.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <cstdio>

#include "identify/common/atomic_file.hpp"
#include "support/test_models.hpp"

namespace identify {
namespace {

using testing::ParseError;
using testing::ParseOk;

// A minimal valid model; tests replace one piece of it to make it wrong.
std::string Model(const std::string& bodies, const std::string& dofs, const std::string& extra = "") {
  return R"({"format": "identify-model/1", "name": "t", "gravity": {"g": 9.81, "include_stiffness": false},
  "measurement_point": "P",
  "points": [{"name": "P", "body": "b1", "position": [0, 0, 1]}],
  "bodies": )" +
         bodies + R"(, "dofs": )" + dofs + extra + "}";
}
const std::string kBody =
    R"([{"name": "b1", "carried_by": "ground", "mass": 10, "cog": [0, 0, 1], "inertia": {"xx": 1, "yy": 1, "zz": 1}}])";
const std::string kDof =
    R"([{"name": "q", "kind": "rotation", "axis": [0, 1, 0], "pivot": [0, 0, 0], "moves": "b1",
        "stiffness": {"start": 1e6, "lower": 1e4, "upper": 1e8}, "damping": {"start": 10, "lower": 1, "upper": 100}}])";

TEST(ModelIo, LoadsTheShippedDroopReinModel) {
  const ChainModel m = testing::DroopRein();
  ASSERT_EQ(m.num_dofs(), 5);
  ASSERT_EQ(m.num_bodies(), 4);
  const char* names[] = {"theta", "beta", "alpha", "zeta", "gamma"};
  for (int i = 0; i < 5; ++i) EXPECT_EQ(m.dofs[static_cast<size_t>(i)].name, names[i]);
  EXPECT_EQ(m.point(m.measurement_point).name, "P");
  EXPECT_FALSE(m.gravity.include_stiffness);
  EXPECT_DOUBLE_EQ(m.bodies[2].inertia(1, 2), -528.0);  // I_yz of the saddle
  EXPECT_EQ(m.bodies[3].parent, 2);                     // spindle carried by the saddle
}

TEST(ModelIo, MinimalModelParses) {
  const ChainModel m = ParseOk(Model(kBody, kDof));
  EXPECT_EQ(m.num_dofs(), 1);
  EXPECT_EQ(m.dofs[0].pivot, Eigen::Vector3d::Zero());
}

TEST(ModelIo, RoundTripThroughJson) {
  const ChainModel a = testing::DroopRein();
  Diagnostics d;
  auto b = ParseChainModel(ChainModelToJson(a).dump(), "roundtrip.json", &d);
  ASSERT_TRUE(b) << d.ToString();
  EXPECT_EQ(ChainModelToJson(a), ChainModelToJson(*b));
  ASSERT_EQ(b->num_bodies(), a.num_bodies());
  for (int i = 0; i < a.num_bodies(); ++i) {
    EXPECT_EQ(b->bodies[static_cast<size_t>(i)].inertia, a.bodies[static_cast<size_t>(i)].inertia);
    EXPECT_EQ(b->bodies[static_cast<size_t>(i)].cog, a.bodies[static_cast<size_t>(i)].cog);
  }
  for (int i = 0; i < a.num_dofs(); ++i) {
    EXPECT_EQ(b->dofs[static_cast<size_t>(i)].pivot, a.dofs[static_cast<size_t>(i)].pivot);
    EXPECT_EQ(b->dofs[static_cast<size_t>(i)].stiffness.start, a.dofs[static_cast<size_t>(i)].stiffness.start);
  }
}

// A fitted model file (every_feature.json: its own objective weights, channel weights, band and
// a covariance): the machine, the fit settings and the covariance come back from load, write to
// a file and load again, each beside the other.
TEST(ModelIo, LoadWriteLoadKeepsTheMachineTheFitSettingsAndTheCovariance) {
  FitRecord first;
  const ChainModel a =
      LoadChainModelOrThrow(testing::SourcePath("tests/fuzz/corpus/model_json/every_feature.json"), &first);
  EXPECT_EQ(first.settings.weight_damping, 0.5);
  EXPECT_EQ(first.settings.weight_receptance, 2.0);
  EXPECT_EQ(first.settings.channel_weights, (std::vector<std::pair<std::string, double>>{{"Hxx", 1.0}, {"Hzy", 0.0}}));
  EXPECT_EQ(first.settings.band_lo_hz, 5.0);
  EXPECT_EQ(first.settings.band_hi_hz, 400.0);
  ASSERT_EQ(first.covariance.names, (std::vector<std::string>{"k_ry", "b_ry"}));
  EXPECT_EQ(first.covariance.matrix(0, 1), -2e9);

  const std::string path =
      ::testing::TempDir() + "identify_model_io_round_trip_" + std::to_string(::getpid()) + ".json";
  WriteFileAtomically(path, ChainModelToJson(a, first).dump(2));
  FitRecord second;
  Diagnostics d;
  const auto b = LoadChainModel(path, &d, &second);
  std::remove(path.c_str());
  ASSERT_TRUE(b) << d.ToString();
  EXPECT_EQ(ChainModelToJson(*b), ChainModelToJson(a));  // the machine
  EXPECT_EQ(second.settings.weight_frequency, first.settings.weight_frequency);
  EXPECT_EQ(second.settings.weight_damping, first.settings.weight_damping);
  EXPECT_EQ(second.settings.weight_receptance, first.settings.weight_receptance);
  EXPECT_EQ(second.settings.weight_residue, first.settings.weight_residue);
  EXPECT_EQ(second.settings.channel_weights, first.settings.channel_weights);
  EXPECT_EQ(second.settings.band_lo_hz, first.settings.band_lo_hz);
  EXPECT_EQ(second.settings.band_hi_hz, first.settings.band_hi_hz);
  EXPECT_EQ(second.covariance.names, first.covariance.names);
  EXPECT_EQ(second.covariance.matrix, first.covariance.matrix);
  EXPECT_EQ(ChainModelToJson(*b, second), ChainModelToJson(a, first));
}

// The machine alone: the record's defaults are written (no "fitted"), and a loader that asks for
// no record still checks the file's fit sections.
TEST(ModelIo, TheFitSectionsAreCheckedWithOrWithoutARecord) {
  const ChainModel m = ParseOk(Model(kBody, kDof));
  const nlohmann::json j = ChainModelToJson(m);
  EXPECT_FALSE(j.contains("fitted"));
  EXPECT_EQ(j["fit"]["weights"]["frequency"], 1.0);
  FitRecord record;
  Diagnostics d;
  ASSERT_TRUE(ParseChainModel(Model(kBody, kDof, R"(, "fit": {"band_hz": [10, 90]})"), "t.json", &d, &record));
  EXPECT_EQ(record.settings.band_hi_hz, 90.0);
  EXPECT_TRUE(record.covariance.empty());
  EXPECT_NE(ParseError(Model(kBody, kDof, R"(, "fit": {"band_hz": [90, 10]})"))
                .find("field 'fit.band_hz': expected 0 <= lo < hi"),
            std::string::npos);
}

const std::string kCausalDof =
    R"([{"name": "q", "kind": "rotation", "axis": [0, 1, 0], "pivot": [0, 0, 0], "moves": "b1",
        "stiffness": {"start": 1e6, "lower": 1e4, "upper": 1e8}, "damping_model": "hysteretic",
        "loss_factor": {"start": 0.15, "lower": 0.01, "upper": 1}, "reference_frequency_hz": 99.6}])";

TEST(ModelIo, CausalHystereticJointRoundTrips) {
  const ChainModel a = ParseOk(Model(kBody, kCausalDof));
  EXPECT_EQ(a.dofs[0].damping_model, DampingModel::kHysteretic);
  EXPECT_EQ(a.dofs[0].reference_hz, 99.6);
  Diagnostics d;
  const auto b = ParseChainModel(ChainModelToJson(a).dump(), "roundtrip.json", &d);
  ASSERT_TRUE(b) << d.ToString();
  EXPECT_EQ(b->dofs[0].reference_hz, 99.6);
  EXPECT_EQ(ChainModelToJson(a), ChainModelToJson(*b));
}

TEST(ModelIo, CausalReferenceMustBePositiveAndOnlyOnAHystereticJoint) {
  std::string bad = Model(kBody, kCausalDof);
  bad.replace(bad.find("99.6"), 4, "-5");
  EXPECT_NE(ParseError(bad).find("field 'dofs[0].reference_frequency_hz': expected a frequency > 0 Hz"),
            std::string::npos)
      << ParseError(bad);
  std::string viscous = Model(kBody, kDof);
  viscous.replace(viscous.find("\"damping\""), 0, "\"reference_frequency_hz\": 50, ");
  EXPECT_NE(ParseError(viscous).find("reference_frequency_hz"), std::string::npos) << ParseError(viscous);
}

TEST(ModelIo, BodiesMayBeListedChildrenFirst) {
  const std::string bodies = R"([
    {"name": "b2", "carried_by": "b1", "mass": 5, "cog": [0, 0, 2], "inertia": {"xx": 1, "yy": 1, "zz": 1}},
    {"name": "b1", "carried_by": "ground", "mass": 10, "cog": [0, 0, 1], "inertia": {"xx": 1, "yy": 1, "zz": 1}}])";
  const ChainModel m = ParseOk(Model(bodies, kDof));
  ASSERT_EQ(m.num_bodies(), 2);
  EXPECT_EQ(m.bodies[0].name, "b1");
  EXPECT_EQ(m.bodies[1].parent, 0);
}

// Bad input: each message names the JSON path and what was expected.
TEST(ModelIo, NotJsonNamesTheLine) {
  EXPECT_NE(ParseError("{\n\"name\": \"x\",\n oops }").find("inline.json:3: error: not valid JSON"), std::string::npos);
}

TEST(ModelIo, MissingFieldIsNamed) {
  std::string text = Model(kBody, kDof);
  text.replace(text.find("\"mass\": 10, "), 12, "");
  EXPECT_NE(ParseError(text).find("field 'bodies[0].mass': missing; this field is required"), std::string::npos);
}

TEST(ModelIo, UnknownKeyIsReportedWithSuggestion) {
  std::string text = Model(kBody, kDof);
  text.replace(text.find("\"stiffness\""), 11, "\"stifness\"");
  const std::string msg = ParseError(text);
  EXPECT_NE(msg.find("field 'dofs[0].stifness': unknown key; did you mean 'stiffness'?"), std::string::npos) << msg;
}

TEST(ModelIo, ZeroOrNegativeMass) {
  std::string text = Model(kBody, kDof);
  text.replace(text.find("\"mass\": 10"), 10, "\"mass\": -3");
  EXPECT_NE(ParseError(text).find("field 'bodies[0].mass': expected a mass > 0 kg, found -3"), std::string::npos);
  text.replace(text.find("\"mass\": -3"), 10, "\"mass\": 0");
  EXPECT_NE(ParseError(text).find("expected a mass > 0 kg, found 0"), std::string::npos);
}

TEST(ModelIo, InertiaNotPositiveDefinite) {
  std::string text = Model(kBody, kDof);
  text.replace(text.find("\"xx\": 1"), 7, "\"xx\": -1");
  EXPECT_NE(ParseError(text).find("field 'bodies[0].inertia': inertia tensor is not positive definite"),
            std::string::npos);
}

TEST(ModelIo, InertiaViolatingTriangleInequality) {
  std::string text = Model(kBody, kDof);
  text.replace(text.find("\"zz\": 1"), 7, "\"zz\": 5");
  EXPECT_NE(ParseError(text).find("violate the triangle inequality"), std::string::npos);
}

TEST(ModelIo, ZeroLengthAxis) {
  std::string text = Model(kBody, kDof);
  text.replace(text.find("\"axis\": [0, 1, 0]"), 17, "\"axis\": [0, 0, 0]");
  EXPECT_NE(ParseError(text).find("field 'dofs[0].axis': axis has zero length"), std::string::npos);
}

TEST(ModelIo, BodyCarriedByNobody) {
  std::string text = Model(kBody, kDof);
  text.replace(text.find("\"carried_by\": \"ground\""), 22, "\"carried_by\": \"gantri\"");
  EXPECT_NE(ParseError(text).find("field 'bodies[0].carried_by': no body named \"gantri\" carries this body"),
            std::string::npos);
}

TEST(ModelIo, CycleInTheChain) {
  const std::string bodies = R"([
    {"name": "b1", "carried_by": "b2", "mass": 10, "cog": [0, 0, 1], "inertia": {"xx": 1, "yy": 1, "zz": 1}},
    {"name": "b2", "carried_by": "b1", "mass": 5, "cog": [0, 0, 2], "inertia": {"xx": 1, "yy": 1, "zz": 1}}])";
  EXPECT_NE(ParseError(Model(bodies, kDof)).find("cycle in the kinematic chain (b1 -> b2 -> b1"), std::string::npos);
}

TEST(ModelIo, BoundsWithLowerAboveUpper) {
  std::string text = Model(kBody, kDof);
  text.replace(text.find("\"lower\": 1e4, \"upper\": 1e8"), 26, "\"lower\": 1e9, \"upper\": 1e8");
  EXPECT_NE(ParseError(text).find("field 'dofs[0].stiffness.lower': lower bound 1e+09 is above upper bound 1e+08"),
            std::string::npos);
}

TEST(ModelIo, StartOutsideBounds) {
  std::string text = Model(kBody, kDof);
  text.replace(text.find("\"start\": 1e6"), 12, "\"start\": 1e9");
  EXPECT_NE(ParseError(text).find("field 'dofs[0].stiffness.start': start value"), std::string::npos);
}

TEST(ModelIo, NonPositiveLowerBoundOfALogParameter) {
  std::string text = Model(kBody, kDof);
  text.replace(text.find("\"lower\": 1, "), 12, "\"lower\": 0, ");
  text.replace(text.find("\"start\": 10,"), 12, "\"start\": 0, ");
  EXPECT_NE(ParseError(text).find("field 'dofs[0].damping.lower': expected a lower bound > 0"), std::string::npos);
}

TEST(ModelIo, WrongTypeIsNamed) {
  std::string text = Model(kBody, kDof);
  text.replace(text.find("\"mass\": 10"), 10, "\"mass\": \"10\"");
  EXPECT_NE(ParseError(text).find("field 'bodies[0].mass': expected a mass in kg, found the string \"10\""),
            std::string::npos);
}

TEST(ModelIo, UnknownBodyInMoves) {
  std::string text = Model(kBody, kDof);
  text.replace(text.find("\"moves\": \"b1\""), 13, "\"moves\": \"b9\"");
  EXPECT_NE(ParseError(text).find("field 'dofs[0].moves': no body named \"b9\""), std::string::npos);
}

TEST(ModelIo, UnknownPivotPoint) {
  std::string text = Model(kBody, kDof);
  text.replace(text.find("\"pivot\": [0, 0, 0]"), 18, "\"pivot\": \"Q\"");
  EXPECT_NE(ParseError(text).find("field 'dofs[0].pivot': no point named \"Q\""), std::string::npos);
}

TEST(ModelIo, MassAndCogMayBeFitted) {
  const std::string bodies = R"([{"name": "b1", "carried_by": "ground",
      "mass": {"start": 10, "lower": 1, "upper": 100},
      "cog": [0, {"start": 0.5, "lower": -1, "upper": 2}, 1], "inertia": {"xx": 1, "yy": 1, "zz": 1}}])";
  const ChainModel m = ParseOk(Model(bodies, kDof));
  EXPECT_FALSE(m.bodies[0].mass_spec.fixed);
  EXPECT_EQ(m.bodies[0].mass, 10);
  EXPECT_FALSE(m.bodies[0].cog_spec[1].fixed);
  EXPECT_TRUE(m.bodies[0].cog_spec[0].fixed);
  EXPECT_EQ(m.bodies[0].cog.y(), 0.5);
  const auto params = ListParameters(m);
  EXPECT_GE(FindParameter(params, "m_b1"), 0);
  EXPECT_GE(FindParameter(params, "cog_y_b1"), 0);
  // Round trip keeps them parameters.
  Diagnostics d;
  auto again = ParseChainModel(ChainModelToJson(m).dump(), "rt.json", &d);
  ASSERT_TRUE(again) << d.ToString();
  EXPECT_FALSE(again->bodies[0].mass_spec.fixed);
  EXPECT_EQ(ChainModelToJson(*again), ChainModelToJson(m));
}

TEST(ModelIo, APivotMayBeFitted) {
  std::string text = Model(kBody, kDof);
  text.replace(text.find("\"pivot\": [0, 0, 0]"), 18, R"("pivot": [0, {"start": 0.5, "lower": -2, "upper": 2}, 0])");
  const ChainModel m = ParseOk(text);
  EXPECT_FALSE(m.dofs[0].pivot_spec[1].fixed);
  EXPECT_TRUE(m.dofs[0].pivot_spec[0].fixed);
  EXPECT_EQ(m.dofs[0].pivot.y(), 0.5);
  const auto params = ListParameters(m);
  const int p = FindParameter(params, "pivot_y_" + m.dofs[0].name);
  ASSERT_GE(p, 0);
  EXPECT_EQ(params[static_cast<size_t>(p)].kind, ParameterKind::kDofPivot);
  // The fitted value moves the pivot itself.
  Eigen::VectorXd v = StartValues(params);
  v[p] = -1.25;
  EXPECT_EQ(WithParameterValues(m, params, v).dofs[0].pivot.y(), -1.25);
  // Round trip keeps it a parameter.
  Diagnostics d;
  auto again = ParseChainModel(ChainModelToJson(m).dump(), "rt.json", &d);
  ASSERT_TRUE(again) << d.ToString();
  EXPECT_FALSE(again->dofs[0].pivot_spec[1].fixed);
  EXPECT_EQ(ChainModelToJson(*again), ChainModelToJson(m));
  // A bad coordinate is named.
  text.replace(text.find("\"pivot\": [0, {"), 14, R"("pivot": ["a", {)");
  EXPECT_NE(ParseError(text).find("dofs[0].pivot[0]"), std::string::npos) << ParseError(text);
}

// The axis a file gives, turned by the parameter's start about axis_turn_about; written back as
// the file gave it.
TEST(ModelIo, AnAxisMayBeTurnedByAParameter) {
  std::string text = Model(kBody, kDof);
  text.replace(
      text.find("\"pivot\": [0, 0, 0]"), 18,
      R"("pivot": [0, 0, 0], "axis_turn": {"start": 0.3, "lower": -0.5, "upper": 0.5}, "axis_turn_about": [0, 0, 2])");
  const ChainModel m = ParseOk(text);
  const CompliantDof& d = m.dofs[0];
  EXPECT_FALSE(d.axis_turn.fixed);
  EXPECT_EQ(d.turn_about, Eigen::Vector3d::UnitZ());
  const Eigen::Vector3d given = ParseOk(Model(kBody, kDof)).dofs[0].axis;
  const Eigen::Vector3d expected = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()) * given;
  EXPECT_LT((d.axis - expected).norm(), 1e-15);
  const auto params = ListParameters(m);
  const int p = FindParameter(params, "turn_" + d.name);
  ASSERT_GE(p, 0);
  Eigen::VectorXd v = StartValues(params);
  v[p] = -0.1;  // from the file's direction, not from where it is now
  EXPECT_LT((WithParameterValues(m, params, v).dofs[0].axis - Eigen::AngleAxisd(-0.1, Eigen::Vector3d::UnitZ()) * given)
                .norm(),
            1e-15);
  Diagnostics diag;
  auto again = ParseChainModel(ChainModelToJson(m).dump(), "rt.json", &diag);
  ASSERT_TRUE(again) << diag.ToString();
  EXPECT_LT((again->dofs[0].axis - d.axis).norm(), 1e-15);
  EXPECT_EQ(ChainModelToJson(*again), ChainModelToJson(m));
}

TEST(ModelIo, MissingFileIsAnError) {
  Diagnostics d;
  EXPECT_FALSE(LoadChainModel("/nonexistent/model.json", &d));
  EXPECT_NE(d.ToString().find("/nonexistent/model.json: error: cannot open for reading"), std::string::npos);
}

TEST(ModelIo, FixedParametersAndTranslations) {
  const std::string dofs = R"([{"name": "s", "kind": "translation", "axis": [0, 0, 2], "moves": "b1",
      "stiffness": {"value": 5e8}, "damping": 1000}])";
  const ChainModel m = ParseOk(Model(kBody, dofs));
  EXPECT_TRUE(m.dofs[0].stiffness.fixed);
  EXPECT_EQ(m.dofs[0].stiffness.start, 5e8);
  EXPECT_TRUE(m.dofs[0].damping.fixed);
  EXPECT_EQ(m.dofs[0].axis, Eigen::Vector3d::UnitZ());  // normalised
}

// A translation's direction may be fitted as a rotation's axis is: the slide's turn is a
// parameter, and the file it is written to gives it back.
TEST(ModelIo, ASlidesDirectionMayBeTurnedByAParameter) {
  const ChainModel m = testing::DroopReinLeaningSlide();
  ASSERT_GE(FindParameter(ListParameters(m), "turn_slide"), 0);
  Diagnostics diag;
  auto again = ParseChainModel(ChainModelToJson(m).dump(), "rt.json", &diag);
  ASSERT_TRUE(again) << diag.ToString();
  const CompliantDof& d = again->dofs[static_cast<size_t>(again->FindDof("slide"))];
  EXPECT_EQ(d.kind, DofKind::kTranslation);
  EXPECT_LT((d.axis - Eigen::AngleAxisd(0.2, Eigen::Vector3d(0.0, 0.6, 0.8)) * Eigen::Vector3d::UnitX()).norm(), 1e-15);
  EXPECT_FALSE(d.axis_turn.fixed);
  EXPECT_EQ(ChainModelToJson(*again), ChainModelToJson(m));
}

}  // namespace
}  // namespace identify
