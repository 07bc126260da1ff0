#pragma once
// Preprocessing of identification data (MATLAB `detrend`, `idfilt` and
// outlier handling), applied per experiment and per channel, inputs and
// outputs alike, in this order:
//
// 1. Outlier clipping (k = clip_outliers > 0). With m = median(x) and the
//    median absolute deviation MAD = median(|x - m|), the robust standard
//    deviation is s = 1.4826 MAD (1.4826 = 1 / Phi^-1(3/4) makes s equal to
//    sigma for Gaussian data), and every sample is clipped to
//        x_t <- min(max(x_t, m - k s), m + k s).
//    A channel with MAD = 0 (e.g. held constant most of the time) is left
//    alone: its bound would clip every sample that moves.
//
// 2. Zero-phase low-pass (f_c = lowpass_hz > 0, f_c < 0.5 / Ts). A 2nd-order
//    Butterworth designed by the bilinear transform with pre-warping,
//        K = tan(pi f_c Ts),  D = 1 + sqrt(2) K + K^2,
//        H(z) = K^2 (1 + 2 z^-1 + z^-2) / D
//               / (1 + 2 (K^2 - 1) / D z^-1 + (1 - sqrt(2) K + K^2) / D z^-2),
//    is run forward, then backward over the result (like MATLAB `filtfilt`):
//    the phases cancel and the magnitude is squared,
//        |G(f)| = |H(f)|^2 = 1 / (1 + (tan(pi f Ts) / tan(pi f_c Ts))^4),
//    so f_c is the -6 dB point of the whole (-3 dB of each pass). Edges: each
//    pass runs over the signal extended by an odd reflection about its end
//    sample (2 x_0 - x_j, j = 1 .. P, P = one cutoff period, at least 9
//    samples, at most N - 1), starting from the filter's steady state at the
//    first extended sample, so that neither an offset nor a slope at the ends
//    causes a start-up transient.
//
// 3. Detrending. constant: x_t <- x_t - mean(x); linear: x_t <- x_t - (a + b t)
//    with (a, b) the least-squares line over the sample index t = 0 .. N-1,
//        b = sum (t - tbar)(x_t - xbar) / sum (t - tbar)^2,  a = xbar - b tbar.
//    An experiment of one sample has no slope: linear falls back to constant.
//
// Clipping comes first so that a spike is neither smeared by the filter nor
// pulls the mean; detrending comes last so that it removes the offset of the
// data the model will actually see.

#include <nlohmann/json.hpp>
#include <string>

#include "ugv/sysid/data/dataset.h"

namespace ugv {

struct Preprocessing {
  enum class Detrend { kNone, kConstant, kLinear };
  Detrend detrend = Detrend::kNone;
  double lowpass_hz = 0.0;     ///< cutoff f_c in Hz; 0: off
  double clip_outliers = 0.0;  ///< k of median +- k * 1.4826 * MAD; 0: off

  /// True when at least one step is switched on.
  bool active() const {
    return detrend != Detrend::kNone || lowpass_hz > 0.0 || clip_outliers > 0.0;
  }
  bool operator==(const Preprocessing&) const = default;
};

/// "none", "constant" or "linear".
std::string ToString(Preprocessing::Detrend d);
/// Inverse of ToString; throws InputError "{where}: 'WORD' is not one of none,
/// constant, linear".
Preprocessing::Detrend ParseDetrend(const std::string& word, const std::string& where);

/// Throws InputError "{where}: ..." unless 0 <= hz (finite) and, when hz > 0
/// and sample_time_s > 0, hz < 0.5 / sample_time_s (the message gives both).
void CheckLowpassHz(double hz, double sample_time_s, const std::string& where);
/// Throws InputError "{where}: ..." unless k is finite and >= 0.
void CheckClipOutliers(double k, const std::string& where);

/// The steps above on every experiment and channel of `data`. `where` names
/// the settings in error messages (a value out of range, a cutoff at or above
/// the Nyquist frequency of `data`).
Dataset Preprocess(const Dataset& data, const Preprocessing& p, const std::string& where);

/// {"detrend": "constant", "lowpass_hz": 0.05, "clip_outliers": 3}, for the
/// provenance of a model file.
nlohmann::json PreprocessingToJson(const Preprocessing& p);
/// Inverse of PreprocessingToJson; strict (unknown keys, wrong types and
/// negative numbers are InputErrors naming `where` and the key). Missing keys
/// keep their defaults.
Preprocessing PreprocessingFromJson(const nlohmann::json& j, const std::string& where);
/// One line, e.g. "clip outliers at median +- 3 * 1.4826 MAD; zero-phase
/// low-pass 0.05 Hz; detrend constant", or "none".
std::string Describe(const Preprocessing& p);

}  // namespace ugv
