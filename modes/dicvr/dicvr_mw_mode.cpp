// DICVR-MW: DICVR with the wavelength interpolated over the screen from control points.
#include "dicvr_mode.hpp"

IFO_EXPORT_MODE(interfero::modes::DicvrMode<true>, "dicvr-mw", "org.interfero.dicvr-mw",
                "Differential-interference-contrast volume rendering, multi-wavelength", "1.0")
