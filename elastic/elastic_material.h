// The "elastic" material kind: its parameter schema and what the step needs of it.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "common/schema.h"
#include "fluids/materials.h"

namespace sph {

struct ElasticParams {
  Real youngs_modulus = 1e5;  // E, Pa
  Real poisson_ratio = 0.3;   // nu
  Real density = 1000;        // rho_0, kg/m^3
  // Kelvin-Voigt damping: sigma = C : (eps + damping_time * d eps/dt). A vibration mode of
  // angular frequency w then has the damping ratio zeta = w * damping_time / 2.
  Real damping_time = 0;      // s
  // Hourglass (zero-energy mode) stabilisation, Ganzenmuller 2015: dimensionless.
  Real hourglass = 0.5;
  int neighbour_cap = 20;     // nearest N reference neighbours (0: all within the support)
  // Support radius of the elastic kernel, in particle spacings of the body. Measured on the
  // cantilever (docs/validation.md): 1.5 is stiffer and closer to beam theory than 2.
  Real kernel_support = 1.5;
  bool kernel_correction = true;
  bool in_pressure = true;    // takes part in SPH pressure (contact with fluid and other bodies)
  Real pressure_stiffness = 0;  // k_int of that pressure, m^2/s^2 (the scene's 0 is read as E / rho_0)

  // Lame parameters of Hooke's law sigma = lambda tr(eps) I + 2 mu eps.
  Real lame_lambda() const {
    return youngs_modulus * poisson_ratio / ((1 + poisson_ratio) * (1 - 2 * poisson_ratio));
  }
  Real lame_mu() const { return youngs_modulus / (2 * (1 + poisson_ratio)); }
  // P-wave speed c_p = sqrt(E (1 - nu) / ((1 + nu)(1 - 2 nu) rho)) (NOTES.md).
  Real p_wave_speed() const { return std::sqrt((lame_lambda() + 2 * lame_mu()) / density); }
  // Explicit step limit at particle spacing dx (metres): (2 / w)(sqrt(1 + zeta^2) - zeta),
  // the fastest mode of a chain, w = 2 c / dx with c = sqrt(c_p^2 + k_int), damped by
  // Kelvin-Voigt at zeta = w t_d / 2 (docs/scene-format.md, "Choosing dt"). An estimate from
  // above: the 3-D body's fastest modes sit higher, which the Courant number absorbs.
  Real stable_dt(Real dx) const;
};

void register_elastic_kind(MaterialRegistry& registry);

// Parameters of a validated "elastic" material; `where` is its JSON path for messages
// ("materials.jelly"). Throws InputError for values the schema cannot express.
ElasticParams elastic_params(const nlohmann::json& params, const std::string& where);

// How the step loop sees an elastic material (SPH pressure part, rest density).
MaterialInfo elastic_material_info(const std::string& name, const ElasticParams& params);

}  // namespace sph
