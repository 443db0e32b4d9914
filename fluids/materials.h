// The material table of a system as the step loop sees it: every material's part in SPH
// pressure and viscosity. Each kind fills this from its own validated parameters.
#pragma once

#include <string>
#include <vector>

#include "common/schema.h"
#include "common/types.h"

namespace sph {

struct MaterialInfo {
  std::string name;
  std::string kind;
  bool takes_part_in_pressure = true;  // fluid always; solids when their scene says so
  bool is_fluid = true;                // fluid particles get viscosity and fluid forces
  Real rest_density = 1000;            // rho_0, kg/m^3
  Real stiffness = 1000;               // k_int in p = k_int (rho - rho_0), m^2/s^2 (= sound speed^2)
  Real viscosity = 0;                  // mu, Pa s
  bool clamp_negative_pressure = true; // p = max(p, 0): no tension at a free surface
};

// The "fluid" kind: its parameter schema and how its parameters become a MaterialInfo.
void register_fluid_kind(MaterialRegistry& registry);
MaterialInfo fluid_material_info(const std::string& name, const nlohmann::json& params);

// Particle mass that puts a cubic lattice of spacing `spacing` (metres) at `rest_density`
// under the poly6 density sum with smoothing radius h (metres), self term included.
Real lattice_mass(Real rest_density, Real spacing, Real h);

}  // namespace sph
