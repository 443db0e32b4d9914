#include "fluids/materials.h"

#include <cmath>

#include "common/kernels.h"

namespace sph {

void register_fluid_kind(MaterialRegistry& registry) {
  Schema s;
  s.field({.name = "rest_density", .type = FieldType::Number, .default_value = 1000.0, .min = 0.0,
           .min_exclusive = true, .unit = "kg/m^3", .description = "rest density rho_0"});
  s.field({.name = "stiffness", .type = FieldType::Number, .default_value = 1000.0, .min = 0.0,
           .min_exclusive = true, .unit = "m^2/s^2",
           .description = "k_int of p = k_int (rho - rho_0); its square root is the sound speed"});
  s.field({.name = "viscosity", .type = FieldType::Number, .default_value = 0.2, .min = 0.0,
           .unit = "Pa s", .description = "dynamic viscosity mu (Muller 2003 viscosity term)"});
  s.field({.name = "clamp_negative_pressure", .type = FieldType::Boolean, .default_value = true,
           .description = "p = max(p, 0): a free surface pulls nothing"});
  registry.add("fluid", std::move(s));
}

MaterialInfo fluid_material_info(const std::string& name, const nlohmann::json& params) {
  MaterialInfo m;
  m.name = name;
  m.kind = "fluid";
  m.rest_density = params.at("rest_density").get<Real>();
  m.stiffness = params.at("stiffness").get<Real>();
  m.viscosity = params.at("viscosity").get<Real>();
  m.clamp_negative_pressure = params.at("clamp_negative_pressure").get<bool>();
  return m;
}

Real lattice_mass(Real rest_density, Real spacing, Real h) {
  // rho = m sum_k W(|k| s) over the lattice offsets k inside the support, so m = rho_0 / sum.
  const Poly6Kernel w(h);
  const int reach = static_cast<int>(std::ceil(h / spacing));
  Real sum = 0;
  for (int z = -reach; z <= reach; ++z)
    for (int y = -reach; y <= reach; ++y)
      for (int x = -reach; x <= reach; ++x) {
        const Real r2 = (x * x + y * y + z * z) * spacing * spacing;
        if (r2 < h * h) sum += w.value_r2(r2);
      }
  return rest_density / sum;
}

}  // namespace sph
