// The constant environment (JSON light "constant") on the host: its power for the light pmf. On the
// device it is one more entry of the lights array, VRC_LIGHT_CONSTANT (kernels/device/lights.h
// samples it and adds it to escaping rays; kernels/ss.cl, kernels/device/nee.h and kernels/pm.cl
// connect to it and emit its photons).
#pragma once

namespace vrc {

// Its power per unit luminance of its radiance: the flux a radiance of 1 sends into the scene's
// bounding sphere of radius R, pi (the inward irradiance) times its area 4 pi R^2.
float environment_power_factor(float scene_radius);

}  // namespace vrc
