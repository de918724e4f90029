// Measured frequency response functions as read from a file: the stage every estimator and the
// fit start from. Values stay in the quantity of the file (so that a file re-written is the file
// read); ToReceptance() gives the displacement-per-force view the model predicts.
#pragma once

#include <Eigen/Core>
#include <complex>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace identify {

enum class FrfQuantity {
  kReceptance,   ///< displacement / force [m/N]
  kMobility,     ///< velocity / force [(m/s)/N]
  kAccelerance,  ///< acceleration / force [(m/s^2)/N]
};

const char* ToString(FrfQuantity q);  ///< "receptance", "mobility", "accelerance"
/// The quantity named by `text` ("receptance", "mobility", "accelerance"), or nullopt.
std::optional<FrfQuantity> QuantityFromString(std::string_view text);
/// The SI units of a quantity as this project writes them: "m/N", "(m/s)/N", "(m/s^2)/N".
const char* SiUnits(FrfQuantity q);
/// True if `units` states the SI units of `q`: its first word, with spaces removed and '²'
/// (UTF-8 or ISO-8859-1) read as ^2, is one of the usual spellings ("(m/s^2)/N", "m/s^2/N",
/// "m/(N*s^2)", ...). Text after the first word ("(m/s^2)/N as labelled by ...") is a comment.
bool UnitsMatchQuantity(FrfQuantity q, std::string_view units);

/// One FRF H_ab over all lines: response along a per force along b.
struct FrfChannel {
  std::string name;     ///< "Hxx".."Hzy" in the point layout; the file's channel name otherwise
  char response = 0;    ///< 'x', 'y', 'z' in the machine frame, or 0 if not known
  char excitation = 0;  ///< 'x', 'y', 'z', or 0 if not known
  /// Response and excitation degrees of freedom as the source labels them, "node:direction"
  /// ("1:+X" from a universal file, "P:x" in the point layout); empty if the source does not say.
  /// Channels with the same label share that DOF (the estimator builds its FRF matrix from them).
  std::string response_dof;
  std::string excitation_dof;
  std::string description;    ///< `# channel_<name>:` text, if any
  Eigen::VectorXcd values;    ///< H at each line, in FrfData::quantity, exp(+i w t) convention
  Eigen::VectorXd coherence;  ///< ordinary coherence 0..1 per line; empty if the file has none
};

/// All FRFs of one file, on one frequency axis.
struct FrfData {
  std::string file;  ///< path as given by the user (for messages)
  /// Header keys in file order (`# key: value`), including format/quantity/units.
  std::vector<std::pair<std::string, std::string>> header;
  /// The line of each header entry in its file (same order as `header`), for messages; shorter
  /// than `header` (or empty) where the entries come from no line of text.
  std::vector<int> header_lines;
  bool point_layout = false;  ///< the 19-column point layout of FORMATS.md
  FrfQuantity quantity = FrfQuantity::kReceptance;
  std::string units;        ///< as written by the source
  Eigen::VectorXd freq_hz;  ///< strictly increasing, > 0 [Hz]
  std::vector<FrfChannel> channels;

  int num_lines() const { return static_cast<int>(freq_hz.size()); }
  int num_channels() const { return static_cast<int>(channels.size()); }
  /// Index of the channel with this response/excitation direction, or -1.
  int FindChannel(char response, char excitation) const;
  /// Index of the channel with this name, or -1.
  int FindChannel(const std::string& name) const;
  /// Header value for `key`, or `fallback`.
  std::string HeaderValue(const std::string& key, const std::string& fallback = "") const;
  /// Line of the header entry `key` in the file (as HeaderValue finds it), or 0 if not known.
  int HeaderLine(const std::string& key) const;
};

/// The same data as receptance [m/N]: mobility / (i w), accelerance / (-w^2). Coherence is kept.
FrfData ToReceptance(const FrfData& data);

}  // namespace identify
