// The renderer options of each integrator in one table: name, type, default, range and a one-line
// meaning. The Renderer (and through it vrcSetRenderer1i/1f), vrcGetIntegratorOption (vrc-render's
// --option typing and --options listing) and the test that docs/c-api.md documents every option at
// its default all read these tables. Each integrator reads its options once, into the typed struct
// the same table declares (PtOptions, RcOptions, PmOptions), instead of looking names up.
#pragma once
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace vrc {

// What a renderer carries from the caller to its integrator: every option of the integrator by
// name (the table's default unless set), with the planner's overrides applied.
using OptionMap = std::map<std::string, double>;

enum class OptionType { Int, Float };

struct OptionSpec {
  const char* name;
  OptionType type;
  double default_value, min, max;
  const char* doc;  // one line; docs/c-api.md says more
};

// X(type, name, default, min, max, one-line meaning) for every option of an integrator.
#define VRC_SEED_OPTION(X, what) \
  X(Int, seed, 0, -2147483648.0, 2147483647.0, "random seed: the same seed, scene and options give the same " what)

// Every integrator's: the progressive render's stop rules (render/progressive.h); both 0 render
// one pass, as without them.
#define VRC_PROGRESSIVE_OPTIONS(X)                                                                               \
  X(Float, target_error, 0, 0, 1e6, "render passes until the estimated relMSE is at most this (0: off)")        \
  X(Float, time_limit, 0, 0, 1e7, "render passes for at most this many seconds (0: off)")

#define VRC_PT_OPTIONS(X)                                                                                        \
  X(Int, spp, 16, 1, 1 << 24, "camera samples (paths) per pixel")                                                \
  VRC_SEED_OPTION(X, "image bits on the same device")                                                           \
  X(Int, max_scatter, -1, -1, 1 << 20, "most scattering events in media per path (-1: unlimited)")               \
  X(Int, max_depth, 1024, 1, 1 << 20, "most interactions (surface bounces and medium scatterings) per path")     \
  X(Int, rr_depth, 5, 1, 1 << 20, "Russian roulette starts after this many interactions")                        \
  X(Int, planner, 1, 0, 1, "the effects planner (docs/plan.md) drops lights shut in away from the camera; 0: none") \
  X(Int, light_sampler, 1, 0, 1, "how light connections choose a light: 1 the light hierarchy, 0 in proportion to power") \
  X(Float, plan_tolerance, 0.01, 1e-6, 1, "share of the image below which the planner skips an effect") \
  X(Int, adaptive, 1, 0, 1, "progressive passes render the pixels short of their share of the samples (0: every pixel every pass)") \
  VRC_PROGRESSIVE_OPTIONS(X)

#define VRC_RC_OPTIONS(X)                                                                                        \
  X(Int, spp, 2, 1, 1 << 16, "camera rays per pixel, each marched through the media and the caches")             \
  VRC_SEED_OPTION(X, "records and image bits whatever the thread count")                                        \
  X(Int, ss_lights, 1, 0, 1, "cached component: single scattering from the lights (with direct_lights 0)")       \
  X(Int, ss_surfaces, 1, 0, 1, "cached component: single scattering from the surfaces")                          \
  X(Int, ms, 1, 0, 1, "cached component: multiple scattering")                                                   \
  X(Int, surface_depth, 1024, 1, 1 << 20, "interactions of the path-traced surface term")                        \
  X(Int, surface_spp, 0, 0, 1 << 20, "samples per pixel of the surface term (0: 16 x spp)")                      \
  X(Int, gather_rays, 8, 0, 1024, "gather rays per camera ray ending on a surface (0: that light is path traced)") \
  X(Float, tolerance, 0.05, 1e-5, 10, "relative error tolerance of the single-scattering valid radius")          \
  X(Int, metric, 2, 1, 2, "valid-radius metric: 1 first-order, 2 second-order (Hessian)")                        \
  X(Float, min_radius, 0, 0, 1e30, "smallest record radius in world units")                                     \
  X(Float, max_radius, 1e30, 0, 1e30, "largest record radius in world units")                                   \
  X(Float, min_radius_px, 0.5, 0, 1e6, "smallest record radius in pixels at the record's camera distance")       \
  X(Float, max_radius_px, 32, 0, 1e6, "largest record radius in pixels (single scattering from lights)")         \
  X(Float, radius_scale, 0.25, 1e-3, 100, "world-space radius scale of the ss_surfaces and ms records")          \
  X(Float, fit_reach, 2, 0, 100, "their gradients are fitted to the records this many radii away (0: no fit)")  \
  X(Int, direct_lights, 2, 0, 64, "light connections per camera segment for single scattering from lights (0: cached)") \
  X(Float, cache_max_g, 0.9, 0, 1, "media with |g| above this are path traced, not cached")                     \
  X(Int, sh_order, 0, -1, 8, "spherical-harmonic order of records in anisotropic media (0: from g; -1: none)")   \
  X(Int, surface_cache, 1, 0, 1, "indirect light at the first surfaces from records on the surfaces")            \
  X(Int, record_samples_irradiance, 512, 1, 1 << 16, "paths per surface record")                                 \
  X(Float, surface_radius_scale, 0.1, 1e-3, 100, "surface records' radius scale")                                \
  X(Int, record_samples, 32, 1, 1 << 16, "light samples per single-scattering record")                           \
  X(Int, record_samples_surfaces, 128, 1, 1 << 16, "directions per ss_surfaces record")                          \
  X(Int, record_samples_ms, 256, 1, 1 << 16, "walks per multiple-scattering record")                             \
  X(Int, record_samples_auto, 0, 0, 1, "the planner scales the records' samples by their share of the image and count (0: as set)") \
  X(Int, cache_check_pixels, 0, 0, 1 << 24, "pixels whose cache error is checked by fresh evaluations (bias_estimate; 0: off)") \
  X(Int, cache_check_samples, 1, 1, 1024, "the checks' samples, times the records'")                            \
  X(Int, cache_check_points, 4, 1, 1024, "points each checked pixel draws per side")                           \
  X(Int, cache_check_skip, 0, 0, 1 << 24, "cached pixels of the check's order passed over first (a pass's check follows the last)") \
  X(Int, march_points, 8, 1, 4096, "march points per camera ray through an opaque medium")                       \
  X(Int, gather_march_points, 4, 1, 4096, "march points per gather ray through an opaque medium")                \
  X(Int, boundary_halvings, 6, 0, 30, "radius halvings allowed at shadow and emission boundaries")              \
  X(Int, rr_depth, 5, 1, 1 << 20, "Russian roulette depth of the surface term")                                  \
  X(Int, planner, 1, 0, 1, "the effects planner (docs/plan.md) skips components and lights that do not matter")  \
  X(Float, plan_tolerance, 0.01, 1e-6, 1, "share of the image below which the planner skips an effect")          \
  X(Int, reuse_cache, 1, 0, 1, "keep the records for the next render of the same content (a camera move)")     \
  X(Int, light_volumes, 1, 0, 1, "connections to point-like and directional lights cross grids by their transmittance volumes (0: ratio tracking)") \
  X(Int, light_sampler, 1, 0, 1, "how light connections choose a light: 1 the light hierarchy, 0 in proportion to power") \
  VRC_PROGRESSIVE_OPTIONS(X)

#define VRC_PM_OPTIONS(X)                                                                                        \
  X(Int, spp, 2, 1, 1 << 16, "camera rays per pixel, each marched through the volume photon map")                \
  VRC_SEED_OPTION(X, "photon maps and image bits whatever the scheduling")                                      \
  X(Int, photons, 1 << 18, 1, 1 << 28, "photon paths emitted")                                                   \
  X(Float, pm_k, 32, 1, 1e6, "photons per estimate at a map's mean density (sets the radii)")                    \
  X(Float, pm_radius, 0, 0, 1e30, "> 0: both maps' radius in world units instead")                               \
  X(Int, march_points, 8, 1, 4096, "march points per camera ray through an opaque medium")                       \
  X(Int, direct_lights, 2, 0, 64, "light connections per camera segment for single scattering from lights")      \
  X(Int, surface_spp, 0, 0, 1 << 20, "paths per pixel of the surface term (0: 16 x spp)")                        \
  X(Int, max_depth, 1024, 1, 1 << 20, "interactions per photon path")                                            \
  X(Int, rr_depth, 5, 1, 1 << 20, "Russian roulette depth of the photon paths and the surface term")         \
  X(Int, light_sampler, 1, 0, 1, "how light connections choose a light: 1 the light hierarchy, 0 in proportion to power") \
  VRC_PROGRESSIVE_OPTIONS(X)

// "auto" (render/auto_choice.cpp): no integrator of its own; it predicts pt's time to the target from
// pt's first passes and lets pm, then rc, race for a share of it (docs/accuracy.md, "Choosing the integrator").
// The options it hands on to the integrator it runs are those both share.
#define VRC_AUTO_OPTIONS(X)                                                                                      \
  VRC_SEED_OPTION(X, "choice and image bits on the same device, unless the race is close to its budget")       \
  X(Int, planner, 1, 0, 1, "the effects planner (docs/plan.md) of the integrator it runs; 0: none")              \
  X(Int, light_sampler, 1, 0, 1, "how light connections choose a light: 1 the light hierarchy, 0 in proportion to power") \
  X(Float, plan_tolerance, 0.01, 1e-6, 1, "share of the image below which the planner skips an effect")          \
  X(Float, race_share, 0.25, 0.01, 1, "share of pt's predicted time rc may take to reach the target before pt renders") \
  X(Float, pm_race_share, 0.6, 0, 1, "share of pt's predicted time pm may take to reach the target (0: pm does not race)") \
  VRC_PROGRESSIVE_OPTIONS(X)

// The typed struct of an integrator: one field per option, of the option's type (float options are
// kept as the double the renderer holds), initialised to the table's default.
#define VRC_OPTION_CTYPE_Int int
#define VRC_OPTION_CTYPE_Float double
#define VRC_OPTION_FIELD(type, name, def, lo, hi, doc) VRC_OPTION_CTYPE_##type name = def;

struct PtOptions {
  VRC_PT_OPTIONS(VRC_OPTION_FIELD)
  static PtOptions from(const OptionMap& options);
};
struct RcOptions {
  VRC_RC_OPTIONS(VRC_OPTION_FIELD)
  static RcOptions from(const OptionMap& options);
};
struct PmOptions {
  VRC_PM_OPTIONS(VRC_OPTION_FIELD)
  static PmOptions from(const OptionMap& options);
};
struct AutoOptions {
  VRC_AUTO_OPTIONS(VRC_OPTION_FIELD)
  static AutoOptions from(const OptionMap& options);
};

// Options of rc set instead of the renderer's (the planner's decisions, plan/plan.h): one optional
// field per option of rc's table, of its type; unset fields leave the renderer's value.
#define VRC_OPTION_OVERRIDE(type, name, def, lo, hi, doc) std::optional<VRC_OPTION_CTYPE_##type> name;
struct RcOverride {
  VRC_RC_OPTIONS(VRC_OPTION_OVERRIDE)
  void apply(RcOptions& options) const;
  // The same into the map the renderer hands rc (by the table's names).
  void apply(OptionMap& options) const;
};
#undef VRC_OPTION_OVERRIDE

// Each integrator's table (the integrator registry, render/integrators.h, names them).
const std::vector<OptionSpec>& pt_option_table();
const std::vector<OptionSpec>& rc_option_table();
const std::vector<OptionSpec>& pm_option_table();
const std::vector<OptionSpec>& auto_option_table();
// The integrators of the registry, in the order vrc-render lists them (render/integrators.cpp).
const std::vector<std::string>& integrator_names();
// The option table of an integrator; null for a name that is not one (render/integrators.cpp).
const std::vector<OptionSpec>* option_table(const std::string& integrator);
// Every option of the integrator at its default (the table must exist).
OptionMap default_options(const std::string& integrator);

// An option's range as docs/c-api.md writes it and the refusals print it: "[1, 65536]",
// "[1e-05, 10]" (%g of the table's bounds; tests/test_options.cpp holds the docs to it).
std::string range_text(const OptionSpec& spec);

// Options that bound one range together: the first may not exceed the second. Checked when a render
// starts (either may be set first), naming both.
struct OptionPair {
  const char* lower;
  const char* upper;
};
const std::vector<OptionPair>& ordered_option_pairs();
// Throws VRC_ERROR_INVALID_ARGUMENT naming the first pair of `options` out of order.
void check_option_pairs(const std::string& integrator, const OptionMap& options);

}  // namespace vrc
