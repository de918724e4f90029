#include "identify/estimation/modal_estimate_io.hpp"

#include <fmt/format.h>

#include <cmath>
#include <numbers>

#include "common/text_numbers.hpp"

namespace identify {

using measurement_detail::ShortestText;

nlohmann::json ModalEstimateJson(const ModalEstimate& e) {
  nlohmann::json j;
  j["status"] = ToString(e.status);
  if (!e.message.empty()) j["message"] = e.message;
  j["band_hz"] = {e.band_lo_hz, e.band_hi_hz};
  j["lines"] = e.num_lines;
  j["references"] = e.num_references;
  j["sub_bands_hz"] = nlohmann::json::array();
  for (const auto& [lo, hi] : e.sub_bands) j["sub_bands_hz"].push_back({lo, hi});
  j["modes"] = nlohmann::json::array();
  for (const auto& m : e.modes) {
    nlohmann::json mj;
    mj["f_hz"] = m.f_hz;
    mj["zeta"] = m.zeta;
    mj["f_hz_std"] = m.f_hz_std;
    mj["zeta_std"] = m.zeta_std;
    mj["pole"] = {{"re", m.pole.real()}, {"im", m.pole.imag()}};
    mj["stable_orders"] = m.num_stable_orders;
    mj["first_stable_order"] = m.first_stable_order;
    mj["f_hz_plscf"] = m.f_hz_plscf;
    mj["zeta_plscf"] = m.zeta_plscf;
    mj["significance"] = m.significance;
    mj["residue_rank_ratio"] = m.residue_rank_ratio;
    nlohmann::json r = nlohmann::json::object();
    for (size_t c = 0; c < e.channel_names.size(); ++c)
      r[e.channel_names[c]] = {{"re", m.residues[static_cast<Eigen::Index>(c)].real()},
                               {"im", m.residues[static_cast<Eigen::Index>(c)].imag()}};
    mj["residues"] = r;
    j["modes"].push_back(mj);
  }
  j["channels"] = nlohmann::json::array();
  for (const auto& c : e.channels)
    j["channels"].push_back({{"name", c.name},
                             {"correlation", c.correlation},
                             {"relative_error", c.relative_error},
                             {"weighted_correlation", c.weighted_correlation},
                             {"weighted_relative_error", c.weighted_relative_error},
                             {"upper_residual", c.upper_residual},
                             {"lower_residual", c.lower_residual}});
  nlohmann::json peaks = nlohmann::json::array();
  for (const auto& p : e.cmif.peaks)
    peaks.push_back({{"f_hz", p.f_hz}, {"curve", p.curve}, {"value", p.value}, {"prominence", p.prominence}});
  j["cmif"] = {{"curves", e.cmif.singular_values.cols()}, {"peaks", peaks}};
  return j;
}

std::string FormatStabilisationCsv(const ModalEstimate& e) {
  std::string out = "band,band_lo_hz,band_hi_hz,order,f_hz,zeta,re_s,im_s,label,physical,mode\n";
  for (const auto& p : e.stabilisation) {
    const auto& [lo, hi] = e.sub_bands[static_cast<size_t>(p.band)];
    out += fmt::format("{},{},{},{},{},{},{},{},{},{},{}\n", p.band, ShortestText(lo), ShortestText(hi), p.order,
                       ShortestText(p.f_hz), ShortestText(p.zeta), ShortestText(p.s.real()), ShortestText(p.s.imag()),
                       p.Label(), p.physical ? 1 : 0, p.mode);
  }
  return out;
}

nlohmann::json StabilisationJson(const ModalEstimate& e) {
  nlohmann::json j;
  j["sub_bands"] = nlohmann::json::array();
  for (const auto& [lo, hi] : e.sub_bands) j["sub_bands"].push_back({lo, hi});
  j["poles"] = nlohmann::json::array();
  for (const auto& p : e.stabilisation)
    j["poles"].push_back({{"band", p.band},
                          {"order", p.order},
                          {"f_hz", p.f_hz},
                          {"zeta", p.zeta},
                          {"re_s", p.s.real()},
                          {"im_s", p.s.imag()},
                          {"label", std::string(1, p.Label())},
                          {"physical", p.physical},
                          {"mode", p.mode}});
  return j;
}

nlohmann::json CmifJson(const Cmif& cmif) {
  nlohmann::json j;
  j["freq_hz"] = std::vector<double>(cmif.freq_hz.data(), cmif.freq_hz.data() + cmif.freq_hz.size());
  j["singular_values"] = nlohmann::json::array();
  for (Eigen::Index c = 0; c < cmif.singular_values.cols(); ++c) {
    const Eigen::VectorXd col = cmif.singular_values.col(c);
    j["singular_values"].push_back(std::vector<double>(col.data(), col.data() + col.size()));
  }
  return j;
}

std::string FormatModalEstimate(const ModalEstimate& e) {
  std::string o;
  o += fmt::format("band {:.6g} to {:.6g} Hz, {} lines, {} reference{} ({} diagram{}: ", e.band_lo_hz, e.band_hi_hz,
                   e.num_lines, e.num_references, e.num_references == 1 ? "" : "s", e.sub_bands.size(),
                   e.sub_bands.size() == 1 ? "" : "s");
  for (size_t b = 0; b < e.sub_bands.size(); ++b)
    o += fmt::format("{}{:.4g}-{:.4g} Hz", b ? ", " : "", e.sub_bands[b].first, e.sub_bands[b].second);
  o += ")\n";
  if (!e.message.empty()) o += fmt::format("status: {} ({})\n", ToString(e.status), e.message);
  o += fmt::format("\nmodes ({}):\n", e.modes.size());
  o += "  mode      f [Hz]  +-std [Hz]      zeta  +-std     orders  significance  rank ratio\n";
  for (size_t m = 0; m < e.modes.size(); ++m) {
    const auto& md = e.modes[m];
    o += fmt::format("  {:>4} {:>11.4f} {:>11.4f} {:>9.5f} {:>8.5f} {:>7}   {:>11.3g} {:>11.3f}\n", m + 1, md.f_hz,
                     md.f_hz_std, md.zeta, md.zeta_std, md.num_stable_orders, md.significance, md.residue_rank_ratio);
  }
  if (!e.modes.empty()) {
    o += "\nresidues R_jc [m/N rad/s] (H_c = sum_j R_jc/(iw - s_j) + conj(R_jc)/(iw - conj(s_j)) + UR_c - LR_c/w^2):\n";
    o += fmt::format("  {:>4}", "mode");
    for (const auto& n : e.channel_names) o += fmt::format(" {:>24}", n);
    o += "\n";
    for (size_t m = 0; m < e.modes.size(); ++m) {
      o += fmt::format("  {:>4}", m + 1);
      for (size_t c = 0; c < e.channel_names.size(); ++c) {
        const auto r = e.modes[m].residues[static_cast<Eigen::Index>(c)];
        o += fmt::format(" {:>11.4g}{:>+11.4g}i ", r.real(), r.imag());
      }
      o += "\n";
    }
  }
  o += "\nfit of the synthesised FRF per channel (band lines, in the file's quantity; weighted: by coherence):\n";
  o += "  channel      correlation  rel. error   weighted corr.  weighted err.   UR [m/N]      LR [m/N rad^2/s^2]\n";
  for (const auto& c : e.channels)
    o += fmt::format("  {:<12} {:>11.5f} {:>11.4f}   {:>14.5f} {:>14.4f}   {:>11.4g}   {:>11.4g}\n", c.name,
                     c.correlation, c.relative_error, c.weighted_correlation, c.weighted_relative_error,
                     c.upper_residual, c.lower_residual);
  o += fmt::format("\nCMIF ({} curve{}): {} peak{}", e.cmif.singular_values.cols(),
                   e.cmif.singular_values.cols() == 1 ? "" : "s", e.cmif.peaks.size(),
                   e.cmif.peaks.size() == 1 ? "" : "s");
  for (size_t i = 0; i < e.cmif.peaks.size(); ++i)
    o += fmt::format("{}{:.5g} Hz{}", i ? ", " : ": ", e.cmif.peaks[i].f_hz,
                     e.cmif.peaks[i].curve > 0 ? fmt::format(" (curve {})", e.cmif.peaks[i].curve + 1) : "");
  o += "\n";
  return o;
}

}  // namespace identify
