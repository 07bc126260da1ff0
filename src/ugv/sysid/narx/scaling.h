#pragma once
// Internal scaling of the data an estimator works on (as MATLAB's nlarx
// normalises regressors and outputs): every input and output channel is
// mapped to  z = (v - offset) / scale  with statistics of the estimation data,
// the model is fitted on z, and its maps are then rescaled exactly to the
// data's units (Nonlinearity::Rescale). Fits are therefore invariant to the
// units of the data (volts or millivolts give the same model, in its units),
// and tolerances, candidate lattices and the divergence guard work on numbers
// of order one whatever the data's magnitude.

#include <Eigen/Core>

#include "ugv/sysid/data/dataset.h"
#include "ugv/sysid/narx/narx.h"

namespace ugv {

struct ChannelScaling {
  Eigen::VectorXd u_offset, u_scale;  ///< per input
  Eigen::VectorXd y_offset, y_scale;  ///< per output

  /// Statistics over all experiments of `d`. Centred: offset = mean, scale =
  /// standard deviation; not centred (for maps that cannot absorb an offset,
  /// e.g. polynomials, whose terms an offset would mix): offset 0, scale = RMS.
  /// A constant channel keeps scale |mean| (or 1 when zero). Throws InputError
  /// naming the channel if its values are too large to scale (non-finite
  /// statistics).
  static ChannelScaling Estimate(const Dataset& d, bool centred);
  /// The identity scaling for `d`'s channels.
  static ChannelScaling Identity(const Dataset& d);

  Dataset Apply(const Dataset& d) const;
  /// The scaling of output `output`'s regressors and target under `layout`.
  RegressorScaling ForOutput(const RegressorLayout& layout, int output) const;
  /// A model fitted on Apply(data), in the data's units.
  NarxModel Unapply(NarxModel scaled) const;
};

}  // namespace ugv
