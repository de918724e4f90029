// The identification problem: the paper's objective (eq. 9) made sound, as least-squares
// residuals that the simplex and Ceres both minimise.
//
// Unknowns x: the free parameters, log(p) for strictly positive ones (stiffness, damping, loss
// factor), p itself otherwise (coupling, sensor angles, window decay), inside their bounds.
//
// Residuals, each divided by its measurement uncertainty and multiplied by sqrt(weight):
//   frequency  r = sqrt(a1) ln(f_model / f_meas) / (sigma_f / f_meas)         per paired mode
//   damping    r = sqrt(a2) ln(zeta_model / zeta_meas) / (sigma_zeta / zeta)  per paired mode
//   residue    r = sqrt(a4) (R_model,c - R_meas,c) / (0.05 |R_meas|)          per paired mode, channel
//   receptance r = sqrt(a3 rho_c) (H_model,c(w) - H_meas,c(w)) / sigma_c(w)    per channel, line
// Squares (not the signed relative errors of eq. 9, which can cancel). Model and measured modes
// are paired by frequency and direction (MAC of the residue pattern), never by index alone.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "identify/dynamics/mbk.hpp"
#include "identify/fit/fit_data.hpp"
#include "identify/modal/poles.hpp"
#include "identify/modal/receptance.hpp"
#include "identify/model/chain_model.hpp"
#include "identify/model/parameters.hpp"

namespace identify {

/// a1..a4 of the objective.
struct ObjectiveWeights {
  double frequency = 1.0;   ///< a1
  double damping = 1.0;     ///< a2
  double receptance = 1.0;  ///< a3
  double residue = 1.0;     ///< a4 (the residue term the paper's conclusion asks for)
};

/// The weights of the model file's "fit" section the data were prepared with (FitData::settings),
/// or `override` where given (a command line's).
ObjectiveWeights ObjectiveWeightsOf(const FitData& data, const std::optional<ObjectiveWeights>& override = {});

/// The receptance alone (a3 = 1, the modal terms off): the misfit the data themselves judge, as
/// held-out lines and the gap to the modal estimate are measured.
inline constexpr ObjectiveWeights kReceptanceOnly{0.0, 0.0, 1.0, 0.0};

/// Floors of the modal uncertainties (relative), used where the estimator's spread is smaller:
/// the spread over model orders understates what a rational-fraction fit really knows.
struct ModalUncertaintyFloor {
  double frequency = 0.002;  ///< 0.2 %
  double damping = 0.05;     ///< 5 %
  double residue = 0.05;     ///< 5 % of the mode's residue norm
};

/// Which measured mode goes with which model pole.
struct ModePairing {
  std::vector<int> model_pole;  ///< per measured mode: index into ModalSolution::s, or -1
  std::vector<double> mac;      ///< per measured mode: MAC of the residue patterns (0..1), or 0
};

/// The workspace of one evaluation (one per thread).
struct FitWorkspace {
  Eigen::VectorXd values;  ///< all parameter values
  Mbk mbk;
  ModalSolution solution;
  bool ok = false;             ///< poles valid and the system physical
  std::string failure;         ///< why not
  mutable ReceptanceMatrix H;  ///< scratch: the receptance at the fitted lines (kept to avoid reallocation)
};

class IdentificationProblem {
 public:
  IdentificationProblem(const ChainModel& model, const FitData& data, ObjectiveWeights weights,
                        ModalUncertaintyFloor floors = {});

  const ChainModel& model() const { return model_; }
  const FitData& data() const { return data_; }
  const std::vector<ParameterInfo>& parameters() const { return params_; }
  const ObjectiveWeights& weights() const { return weights_; }
  /// Indices (into parameters()) of the free parameters, in the order of x.
  const std::vector<int>& free() const { return free_; }
  int num_free() const { return static_cast<int>(free_.size()); }
  std::vector<std::string> free_names() const;

  Eigen::VectorXd StartX() const;
  Eigen::VectorXd LowerX() const { return lower_x_; }
  Eigen::VectorXd UpperX() const { return upper_x_; }
  /// All parameter values from x (fixed ones from the model).
  Eigen::VectorXd Values(const Eigen::VectorXd& x) const;
  /// x of all parameter values (inverse of Values).
  Eigen::VectorXd XOf(const Eigen::VectorXd& values) const;
  /// dp/dx of each free parameter (p for log-scaled ones, 1 otherwise).
  Eigen::VectorXd ValueDerivative(const Eigen::VectorXd& x) const;

  FitWorkspace MakeWorkspace() const;
  /// M, B, K and the poles at x. Returns ws->ok.
  bool Evaluate(const Eigen::VectorXd& x, FitWorkspace* ws) const;

  /// Pairs measured modes with the model's modes (Hungarian assignment on frequency and MAC).
  ModePairing PairModes(const FitWorkspace& ws) const;

  int num_modal_residuals() const { return static_cast<int>(data_.modes.size()) * (2 + 2 * data_.num_channels()); }
  int num_receptance_residuals() const { return 2 * data_.num_lines() * data_.num_channels(); }

  /// Modal residuals for a pairing; `J` (num_modal_residuals x num_free), if given, is filled
  /// with the analytic Jacobian. Unpaired measured modes get a fixed penalty residual.
  void ModalResiduals(const FitWorkspace& ws, const ModePairing& pairing, double* r, Eigen::MatrixXd* J) const;
  /// Receptance residuals (num_receptance_residuals), order: channel, line, (re, im); `J` the
  /// analytic Jacobian (dH/dp = -H dZ/dp H).
  void ReceptanceResiduals(const FitWorkspace& ws, double* r, Eigen::MatrixXd* J) const;

  /// The scalar objective sum r^2 at x (for the simplex), re-pairing modes; receptance terms
  /// only if `with_receptance`. Returns +inf where the model is not physical.
  double Objective(const Eigen::VectorXd& x, bool with_receptance, FitWorkspace* ws) const;

  /// The observed receptance of every fit channel at the fitted lines (lines x channels).
  Eigen::MatrixXcd ModelReceptance(const FitWorkspace& ws) const;
  /// The same at any frequencies (for plots): lines x channels.
  Eigen::MatrixXcd ModelReceptanceAt(const FitWorkspace& ws, const Eigen::VectorXd& omega) const;
  /// Observed residue of model pole j at each fit channel.
  Eigen::VectorXcd ModelResidues(const FitWorkspace& ws, int pole) const;
  /// Observed pole (s - window decay).
  std::complex<double> ObservedPole(const FitWorkspace& ws, int pole) const;

  /// Penalty residual of a measured mode no model mode can be paired with.
  static constexpr double kUnpairedPenalty = 30.0;

 private:
  void SensorAngles(const Eigen::VectorXd& values, double angle[3]) const;

  ChainModel model_;
  FitData data_;
  ObjectiveWeights weights_;
  ModalUncertaintyFloor floors_;
  std::vector<ParameterInfo> params_;
  std::vector<int> free_;
  Eigen::VectorXd fixed_values_;
  Eigen::VectorXd lower_x_, upper_x_;
  std::vector<double> sigma_lnf_, sigma_lnzeta_, sigma_residue_;  ///< per measured mode
};

}  // namespace identify
