// A simulated export of an object's images (clps-infer and clps-eval --requantise; docs/inputs.md,
// "Re-exposure"): every channel value v of every image, a fraction of full scale as read from its
// file, becomes
//   round(clamp(v * exposure, 0, 1) * (2^bits - 1)) / (2^bits - 1),
// as if the capture had been exposed `exposure` times as long (clipping what goes over full scale)
// and saved at `bits` bits. 8 at exposure 1 turns a 16-bit DiLiGenT object into its 8-bit export
// (value / 257, rounded); 8 at 0.3 into a darker one, where dark pixels keep only a few grey
// levels. Applied per channel while loading (LoadOptions::requantisation), before the grey mean
// and the division by the light's intensity, as a camera would; the data's bit depth becomes
// `bits`.
#pragma once

#include <string>

namespace clps::ps {

struct Requantisation {
  int bits = 0;          // 8 or 16; 0: the files as they are
  double exposure = 1;   // positive, finite
  std::string spec = "none";  // as written on the command line
  bool active() const { return bits != 0; }
  // One channel value (a fraction of full scale) as the export stores it.
  float apply(float v) const;
};

// "none", "BITS" or "BITS:EXPOSURE" (e.g. "8", "8:0.3"). Throws clps::Error naming the option for
// junk, bits other than 8 and 16, and an exposure that is not a positive finite number.
Requantisation parseRequantisation(const std::string& spec);

}  // namespace clps::ps
