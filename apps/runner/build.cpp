#include "runner/build.h"

#include <malloc.h>

#include <fstream>
#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <sstream>

#include "common/fill.h"
#include "common/particle_file.h"
#include "elastic/elastic_solid.h"
#include "fracture/material_presets.h"
#include "fracture/tearing.h"

namespace sph {

MaterialRegistry default_material_registry() {
  MaterialRegistry registry;
  register_fluid_kind(registry);
  register_elastic_kind(registry);
  register_tearing_fields(registry);
  register_fibre_fields(registry);
  register_material_presets(registry);
  return registry;
}

std::uint64_t default_max_particles() {
  // About 1 KiB per particle covers the particle arrays, neighbour lists and outputs.
  constexpr std::uint64_t bytes_per_particle = 1024;
  std::uint64_t available_kib = 0;
  std::ifstream meminfo("/proc/meminfo");
  std::string key;
  std::uint64_t value;
  std::string unit;
  while (meminfo >> key >> value >> unit)
    if (key == "MemAvailable:") available_kib = value;
  const std::uint64_t index_limit = static_cast<std::uint64_t>(std::numeric_limits<Index>::max());
  if (available_kib == 0) return 10'000'000;
  return std::min(index_limit, available_kib * 1024 / bytes_per_particle);
}

namespace {

// Per-particle attributes that override a material's value where a region or a particle
// file sets them (NaN: not set).
const std::vector<std::string> kOverrideAttributes = {"rigidity", "tear_threshold", "penalty", "fibre_x", "fibre_y",
                                                      "fibre_z"};

std::string where(const Scene& scene, const std::string& path) {
  return scene.source_path.empty() ? path : scene.source_path + ": " + path;
}

MaterialInfo material_info(const MaterialDesc& m, const std::string& file) {
  if (m.kind == "fluid") return fluid_material_info(m.name, m.params);
  if (m.kind == "elastic") {
    try {
      return elastic_material_info(m.name, elastic_params(m.params, "materials." + m.name));
    } catch (const InputError& e) {
      throw InputError(file, e.what());
    }
  }
  throw InputError(file, "materials." + m.name + ".kind: no builder for kind '" + m.kind + "'");
}

}  // namespace

std::unique_ptr<System> build_system(const Scene& scene, const BuildOptions& options) {
  const std::uint64_t budget = options.max_particles ? options.max_particles : default_max_particles();
  SystemSetup setup;
  setup.scene = scene;
  for (const auto& m : scene.materials) setup.materials.push_back(material_info(m, scene.source_path));
  for (std::size_t e = 0; e < scene.emitters.size(); ++e)
    if (scene.materials[scene.material_index(scene.emitters[e].material)].kind != "fluid")
      throw InputError(scene.source_path, "emitters." + std::to_string(e) +
                                              ".material: emitters make fluid only (an emitted solid would have "
                                              "no reference neighbours)");

  // Check the budget before allocating anything, with the bounding-box bound on each body's
  // count (at most a few times the exact count for compact shapes); the exact total is
  // checked after filling. Name the body that contributes most.
  std::uint64_t planned = 0, largest = 0;
  std::size_t largest_body = 0;
  for (std::size_t b = 0; b < scene.bodies.size(); ++b) {
    if (!scene.bodies[b].shape) continue;
    const std::uint64_t n = lattice_upper_bound(*scene.bodies[b].shape, scene.bodies[b].spacing);
    planned = n > UINT64_MAX - planned ? UINT64_MAX : planned + n;
    if (n >= largest) largest = n, largest_body = b;
  }
  const auto refuse = [&](std::uint64_t count, const char* how) {
    std::ostringstream msg;
    msg << "bodies." << largest_body << ".spacing: the scene would create " << how << count
        << " particles, more than the limit of " << budget << " (--max-particles); is the spacing a typo?";
    throw InputError(scene.source_path, msg.str());
  };
  if (planned / 8 > budget) refuse(planned, "up to ");

  ParticleSet& p = setup.particles;
  std::map<std::string, std::vector<Real>> overrides;  // kOverrideAttributes, per particle
  for (const auto& name : kOverrideAttributes) overrides[name];
  std::vector<Real> spacing_of;  // per particle: the spacing its mass is calibrated for
  std::vector<std::int32_t> body_of;  // per particle: the body it came from
  for (std::size_t b = 0; b < scene.bodies.size(); ++b) {
    const BodyDesc& body = scene.bodies[b];
    const std::string path = "bodies." + std::to_string(b);
    const int body_material = scene.material_index(body.material);
    if (body.shape) {
      const auto points = fill_lattice(*body.shape, body.spacing, body.jitter, scene.solver.seed + b);
      p.reserve(p.size() + points.size());
      for (const auto& x : points) {
        p.add(x, body.velocity, 0, body_material);
        spacing_of.push_back(body.spacing);
        body_of.push_back(static_cast<std::int32_t>(b));
      }
    } else {
      io::ParticleFileData data;
      try {
        data = io::read_particle_file(body.particle_file);
      } catch (const InputError& e) {
        throw InputError(scene.source_path, path + ".particle_file: " + e.what());
      }
      if (p.size() + data.positions.size() > budget)
        throw InputError(body.particle_file, "holds " + std::to_string(data.positions.size()) +
                                                 " particles, more than the limit of " + std::to_string(budget));
      for (const auto& [name, values] : data.attributes)
        if (!p.attributes.count(name)) p.attributes[name].assign(p.size(), 0.0);
      const std::size_t first = p.size();
      for (std::size_t k = 0; k < data.positions.size(); ++k) {
        int mat = body_material;
        if (!data.material.empty()) {
          mat = scene.material_index(data.material[k]);
          if (mat < 0)
            throw InputError(body.particle_file, "particle " + std::to_string(k) + ": unknown material '" +
                                                     data.material[k] + "'");
        }
        const Vec3& x = data.positions[k];
        Aabb domain{scene.domain.min, scene.domain.max};
        if (!domain.contains(x))
          throw InputError(body.particle_file, "particle " + std::to_string(k) + " lies outside the domain (" +
                                                   where(scene, "domain") + ")");
        p.add(x, body.velocity, 0, mat);
        spacing_of.push_back(body.spacing);
        body_of.push_back(static_cast<std::int32_t>(b));
      }
      for (const auto& [name, values] : data.attributes) {
        for (std::size_t k = 0; k < values.size(); ++k) p.attributes[name][first + k] = values[k];
        if (!overrides.count(name)) continue;
        auto& o = overrides[name];
        o.resize(p.size(), std::numeric_limits<Real>::quiet_NaN());
        for (std::size_t k = 0; k < values.size(); ++k) o[first + k] = values[k];
      }
    }
  }

  if (p.size() > budget) refuse(p.size(), "");

  // Regions reassign materials and set attribute maps, in scene order; later regions win.
  for (std::size_t r = 0; r < scene.regions.size(); ++r) {
    const RegionDesc& region = scene.regions[r];
    const int mat = region.material.empty() ? -1 : scene.material_index(region.material);
    for (const auto& [name, value] : region.attributes) {
      const std::string path = "regions." + std::to_string(r) + ".attributes." + name;
      if (!overrides.count(name)) {
        std::string msg = path + ": unknown attribute (known: rigidity, tear_threshold, penalty, fibre_x, fibre_y, fibre_z)";
        const std::string near = closest_name(name, kOverrideAttributes);
        if (!near.empty()) msg += "; did you mean '" + near + "'?";
        throw InputError(scene.source_path, msg);
      }
      if ((name == "rigidity" || name == "penalty") && !(value >= 0 && value <= 1))
        throw InputError(scene.source_path, path + ": expected a number in [0, 1], got " + format_number(value));
      if (name == "tear_threshold" && !(value > 0))
        throw InputError(scene.source_path, path + ": expected a number > 0 (Pa), got " + format_number(value));
    }
    for (std::size_t i = 0; i < p.size(); ++i) {
      if (!region.shape.contains(p.position[i])) continue;
      if (mat >= 0) p.material[i] = mat;
      for (const auto& [name, value] : region.attributes) {
        auto& o = overrides[name];
        o.resize(p.size(), std::numeric_limits<Real>::quiet_NaN());
        o[i] = value;
      }
    }
  }
  for (auto& [name, o] : overrides)
    if (!o.empty()) o.resize(p.size(), std::numeric_limits<Real>::quiet_NaN());
  for (std::size_t i = 0; i < overrides["rigidity"].size(); ++i) {
    const Real g = overrides["rigidity"][i];
    if (std::isfinite(g) && !(g >= 0 && g <= 1))
      throw InputError(scene.source_path, "particle id " + std::to_string(p.id[i]) +
                                              ": attribute rigidity must be in [0, 1], got " + format_number(g));
  }
  for (std::size_t i = 0; i < overrides["penalty"].size(); ++i) {
    const Real b = overrides["penalty"][i];
    if (std::isfinite(b) && !(b >= 0 && b <= 1))
      throw InputError(scene.source_path, "particle id " + std::to_string(p.id[i]) +
                                              ": attribute penalty must be in [0, 1], got " + format_number(b));
  }
  for (std::size_t i = 0; i < overrides["tear_threshold"].size(); ++i) {
    const Real t = overrides["tear_threshold"][i];
    if (std::isfinite(t) && !(t > 0))
      throw InputError(scene.source_path, "particle id " + std::to_string(p.id[i]) +
                                              ": attribute tear_threshold must be > 0 (Pa), got " + format_number(t));
  }
  for (const auto& f : scene.fixed)
    for (std::size_t i = 0; i < p.size(); ++i)
      if (f.shape.contains(p.position[i])) p.flags[i] |= kFixed;
  setup.handle_of.assign(p.size(), -1);
  for (std::size_t h = 0; h < scene.handles.size(); ++h) {
    std::size_t members = 0;
    for (std::size_t i = 0; i < p.size(); ++i)
      if (scene.handles[h].shape.contains(p.position[i]) && setup.handle_of[i] < 0) {
        setup.handle_of[i] = static_cast<std::int32_t>(h);
        p.flags[i] |= kKinematic;
        ++members;
      }
    if (members == 0)
      throw InputError(scene.source_path, "handles." + std::to_string(h) + ".shape: holds no particle");
  }

  // Masses last, so a region's material sets the density its particles are calibrated for.
  const Real scale = scene.units.sim_scale, h = scene.solver.smoothing_radius;
  for (std::size_t i = 0; i < p.size(); ++i)
    p.mass[i] = lattice_mass(setup.materials[p.material[i]].rest_density, spacing_of[i] * scale, h);
  for (const auto& e : scene.emitters)
    setup.emitter_mass.push_back(
        lattice_mass(setup.materials[scene.material_index(e.material)].rest_density, e.spacing * scale, h));

  // The elastic material plugs in only when some particle is elastic.
  std::vector<std::optional<ElasticParams>> elastic(scene.materials.size());
  bool any_elastic = false;
  for (std::size_t m = 0; m < scene.materials.size(); ++m)
    if (scene.materials[m].kind == "elastic")
      elastic[m] = elastic_params(scene.materials[m].params, "materials." + scene.materials[m].name);
  for (auto m : p.material)
    if (elastic[m]) any_elastic = true;

  // The tearing subsystem plugs in only when something can tear: an elastic particle whose
  // material has a tearing block or whose threshold a map sets, or a scheduled cut.
  std::vector<std::optional<TearingParams>> tearing(scene.materials.size());
  std::vector<std::optional<FibreParams>> fibres(scene.materials.size());
  for (std::size_t m = 0; m < scene.materials.size(); ++m) {
    if (!elastic[m]) continue;
    if (has_tearing(scene.materials[m].params)) tearing[m] = tearing_params(scene.materials[m].params);
    if (has_fibres(scene.materials[m].params)) {
      fibres[m] = fibre_params(scene.materials[m].params);
      const std::string where = "materials." + scene.materials[m].name + ".fibres.";
      if ((fibres[m]->field == FibreParams::Field::Uniform || fibres[m]->field == FibreParams::Field::SurfaceTangent) &&
          !(fibres[m]->direction.norm() > 0))
        throw InputError(scene.source_path, where + "direction: expected a nonzero vector, got [0,0,0]");
      if (fibres[m]->field == FibreParams::Field::AroundAxis && !(fibres[m]->axis.norm() > 0))
        throw InputError(scene.source_path, where + "axis: expected a nonzero vector, got [0,0,0]");
    }
  }
  bool any_tearing = !scene.cuts.empty() || !scene.cut_paths.empty();
  for (std::size_t i = 0; i < p.size(); ++i)
    if (elastic[p.material[i]] && (tearing[p.material[i]] || fibres[p.material[i]] ||
                                   (!overrides["tear_threshold"].empty() && std::isfinite(overrides["tear_threshold"][i]))))
      any_tearing = true;
  Tearing::ParticleMaps maps;
  maps.rigidity = overrides["rigidity"];
  maps.threshold = overrides["tear_threshold"];
  maps.penalty = overrides["penalty"];
  const auto& fx = overrides["fibre_x"];
  const auto& fy = overrides["fibre_y"];
  const auto& fz = overrides["fibre_z"];
  if (!fx.empty() || !fy.empty() || !fz.empty()) {
    maps.fibre.assign(p.size(), Vec3::Constant(std::numeric_limits<Real>::quiet_NaN()));
    for (std::size_t i = 0; i < p.size(); ++i) {
      const Real x = fx.empty() ? NAN : fx[i], y = fy.empty() ? NAN : fy[i], z = fz.empty() ? NAN : fz[i];
      if (std::isnan(x) && std::isnan(y) && std::isnan(z)) continue;
      // A map sets the whole vector; a missing component counts as 0.
      maps.fibre[i] = Vec3(std::isnan(x) ? 0 : x, std::isnan(y) ? 0 : y, std::isnan(z) ? 0 : z);
      if (!(maps.fibre[i].norm() > 0))
        throw InputError(scene.source_path, "particle id " + std::to_string(p.id[i]) +
                                                ": attributes fibre_x, fibre_y, fibre_z give a zero fibre");
    }
  }
  if (!any_elastic && (!scene.cuts.empty() || !scene.cut_paths.empty()))
    throw InputError(scene.source_path, std::string(scene.cuts.empty() ? "cut_paths" : "cuts") +
                                            ": the scene has no elastic particles to cut");

  auto system = std::make_unique<System>(std::move(setup));
  if (any_elastic) {
    auto solid = std::make_unique<ElasticSolid>(*system, std::move(elastic), body_of, spacing_of);
    ElasticSolid& solid_ref = *solid;
    system->add_extension(std::move(solid));
    if (any_tearing || options.always_cuttable)
      system->add_extension(std::make_unique<Tearing>(solid_ref, *system, std::move(tearing), std::move(maps),
                                                      CutSchedule(scene.cuts, scene.cut_paths, scene.units.sim_scale),
                                                      std::move(fibres)));
  }
  // The set-up's scratch (the fill, the reference pairs' search with its distances) was
  // freed inside the heap, where glibc keeps it: hand those pages back (the 24k elastic
  // block's resident growth 2,274 -> 2,229 bytes a particle).
  malloc_trim(0);
  return system;
}

}  // namespace sph
