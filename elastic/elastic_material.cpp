#include "elastic/elastic_material.h"

#include <cmath>

namespace sph {

void register_elastic_kind(MaterialRegistry& registry) {
  Schema s;
  s.field({.name = "youngs_modulus", .type = FieldType::Number, .default_value = 1e5, .min = 0.0,
           .min_exclusive = true, .unit = "Pa", .description = "Young's modulus E"});
  s.field({.name = "poisson_ratio", .type = FieldType::Number, .default_value = 0.3, .min = -1.0,
           .max = 0.5, .min_exclusive = true, .max_exclusive = true, .description = "Poisson ratio nu"});
  s.field({.name = "density", .type = FieldType::Number, .default_value = 1000.0, .min = 0.0,
           .min_exclusive = true, .unit = "kg/m^3", .description = "rest density rho_0"});
  s.field({.name = "damping_time", .type = FieldType::Number, .default_value = 0.0, .min = 0.0, .unit = "s",
           .description = "Kelvin-Voigt strain-rate damping: sigma = C:(eps + t_d deps/dt); a mode of "
                          "angular frequency w gets the damping ratio w t_d / 2"});
  s.field({.name = "hourglass", .type = FieldType::Number, .default_value = 0.5, .min = 0.0,
           .description = "zero-energy-mode stabilisation coefficient (Ganzenmuller 2015); 0 turns it off"});
  s.field({.name = "neighbours", .type = FieldType::Any, .default_value = 20,
           .description = "reference neighbours per particle: the nearest N within h (ties by distance, "
                          "then id), or \"all\""});
  s.field({.name = "kernel_support", .type = FieldType::Number, .default_value = 1.5, .min = 1.0, .max = 4.0,
           .min_exclusive = true, .unit = "spacings",
           .description = "support radius of the elastic cubic-spline kernel, in particle spacings of the body "
                          "(1.5: the 18 nearest lattice neighbours; 2: 26, cut to the nearest 20 by the cap)"});
  s.field({.name = "kernel_correction", .type = FieldType::Boolean, .default_value = true,
           .description = "corrected kernel gradients (exact linear fields; pseudo-inverse where singular)"});
  s.field({.name = "in_pressure", .type = FieldType::Boolean, .default_value = true,
           .description = "takes part in SPH pressure: fluid pushes it, bodies and pieces collide"});
  s.field({.name = "pressure_stiffness", .type = FieldType::Number, .default_value = 0.0, .min = 0.0,
           .unit = "m^2/s^2", .description = "k_int of that SPH pressure (0: E / rho_0)"});
  registry.add("elastic", std::move(s));
  // What the quality presets (common/quality.h) mean here: the nearest-N cap (the trade
  // study, docs/speed-accuracy.md: at the default support of 1.5 spacings a lattice particle
  // has 18 neighbours, so 20 and "all" agree there).
  registry.add_quality_defaults("elastic", "interactive", {{"neighbours", 12}});
  registry.add_quality_defaults("elastic", "balanced", {{"neighbours", 20}});
  registry.add_quality_defaults("elastic", "accurate", {{"neighbours", "all"}});
}

ElasticParams elastic_params(const nlohmann::json& params, const std::string& where) {
  ElasticParams e;
  e.youngs_modulus = params.at("youngs_modulus").get<Real>();
  e.poisson_ratio = params.at("poisson_ratio").get<Real>();
  e.density = params.at("density").get<Real>();
  e.damping_time = params.at("damping_time").get<Real>();
  e.hourglass = params.at("hourglass").get<Real>();
  const nlohmann::json& n = params.at("neighbours");
  if (n.is_string() && n.get<std::string>() == "all") {
    e.neighbour_cap = 0;
  } else if (n.is_number() && n.get<double>() >= 1 && n.get<double>() <= 1000 &&
             n.get<double>() == std::floor(n.get<double>())) {
    e.neighbour_cap = static_cast<int>(n.get<double>());
  } else {
    throw InputError("", where + ".neighbours: expected an integer from 1 to 1000 or \"all\", got " +
                             describe_json(n));
  }
  e.kernel_support = params.at("kernel_support").get<Real>();
  e.kernel_correction = params.at("kernel_correction").get<bool>();
  e.in_pressure = params.at("in_pressure").get<bool>();
  e.pressure_stiffness = params.at("pressure_stiffness").get<Real>();
  if (e.pressure_stiffness == 0) e.pressure_stiffness = e.youngs_modulus / e.density;
  return e;
}

MaterialInfo elastic_material_info(const std::string& name, const ElasticParams& params) {
  MaterialInfo m;
  m.name = name;
  m.kind = "elastic";
  m.is_fluid = false;
  m.takes_part_in_pressure = params.in_pressure;
  m.rest_density = params.density;
  m.stiffness = params.pressure_stiffness;
  m.viscosity = 0;  // a fluid-solid pair gets the mean: half the fluid's viscosity
  m.clamp_negative_pressure = true;
  return m;
}

Real ElasticParams::stable_dt(Real dx) const {
  const Real c_p = p_wave_speed();
  const Real c = std::sqrt(c_p * c_p + (in_pressure ? pressure_stiffness : 0));
  const Real omega = 2 * c / dx, zeta = omega * damping_time / 2;
  // The chain's damped limit with zeta taken once: measured on the jelly drop, the body runs
  // up to 0.87 of it at nu <= 0.3 and 0.48 at nu = 0.45 (docs/stability.md). Kelvin-Voigt
  // damps the chain's top mode less than a penalty damper on v_eval would (that bound,
  // damped_leapfrog_limit, is 0.6 of this and would halve the step for nothing).
  return 2 / omega * (std::sqrt(1 + zeta * zeta) - zeta);
}

}  // namespace sph
