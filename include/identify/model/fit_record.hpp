// What a model file holds besides the machine (ChainModel, model/chain_model.hpp): the settings
// of its fit, written by hand or kept from the fit that wrote the file, and, once a fit wrote it,
// the covariance of the fitted parameters. The loader returns it beside the ChainModel and the
// writer writes it beside it (model/model_io.hpp), so that a fitted model is a model file every
// command accepts while the machine's description stays the machine's.
#pragma once

#include <Eigen/Core>
#include <string>
#include <utility>
#include <vector>

namespace identify {

/// Weights of the fit's objective (the paper's eq. 9 made sound; see ObjectiveWeights in
/// fit/identification_problem.hpp) and the data it fits: the file's "fit" section.
struct FitSettings {
  double weight_frequency = 1.0;   ///< a1
  double weight_damping = 1.0;     ///< a2
  double weight_receptance = 1.0;  ///< a3
  double weight_residue = 1.0;     ///< the residue term the paper's conclusion asks for
  /// rho_w per channel name (Hxx, Hyx, ...); channels absent here have weight 1.
  std::vector<std::pair<std::string, double>> channel_weights;
  double band_lo_hz = 0.0;  ///< lines below are not fitted (0: from the data's coherence)
  double band_hi_hz = 0.0;  ///< lines above are not fitted (0: all)
};

/// The covariance of a fitted model's free parameters [SI^2], as the fit wrote it: rows and
/// columns named by `names` (as ListParameters of model/parameters.hpp names them). Empty for a
/// model that was not fitted. The file's "fitted.covariance".
struct FittedCovariance {
  std::vector<std::string> names;
  Eigen::MatrixXd matrix;

  bool empty() const { return names.empty(); }
};

/// A model file's part beyond the machine.
struct FitRecord {
  FitSettings settings;
  FittedCovariance covariance;
};

}  // namespace identify
