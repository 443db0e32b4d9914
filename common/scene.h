// The scene description: the generic parts of a scene file (units, solver, domain, bodies,
// regions, boundaries, outputs), already validated. Material parameters stay JSON here:
// each material kind registers its own schema (common/schema.h) and reads its own fields.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "common/shapes.h"
#include "common/types.h"

namespace sph {

struct Units {
  std::string length = "m";  // name of the scene's length unit, for the record
  Real sim_scale = 1;        // metres per scene unit (FLUIDS: 0.004)
};

struct PointGravity {
  Vec3 center = Vec3::Zero();  // scene units
  Real strength = 0;           // m/s^2 toward the centre
};

struct SolverSettings {
  Real dt = 0.001;                       // s
  Vec3 gravity{0, 0, -9.8};              // m/s^2
  Real smoothing_radius = 0.01;          // h, metres (kernel support)
  Real particle_radius = 0.004;          // metres; walls and colliders push within 2 radii
  std::optional<long> steps;             // exactly one of steps / duration
  std::optional<Real> duration;          // s
  Real acceleration_limit = 0;           // m/s^2 cap on the SPH (pressure + viscosity) acceleration; 0 = none
  std::optional<PointGravity> point_gravity;
  std::uint64_t seed = 1;                // emitters' and jitter's random numbers
  // Adaptive step (fluids/time_step.h): each step takes dt = min(dt, courant * dt_cfl).
  bool adaptive_dt = false;              // dt_policy "adaptive" (else "fixed": always dt)
  Real courant = 0.4;                    // C
  Real dt_min = 0;                       // s: an adaptive step below it stops the run as unstable
  // Every lattice spacing (bodies, emitters), h and particle_radius were multiplied by this
  // (already applied to the values here); quality presets set it.
  Real spacing_scale = 1;
  // Particles renumbered in spatial (cell) order now and then, for memory locality; results
  // follow the particles by persistent id. Off: they keep their creation order.
  bool spatial_sort = true;
  // Renormalised kernel gradients in the SPH pressure force (the isotropic part of Bonet and
  // Lok 1999; fluids/pressure_correction.cpp): a linear pressure field pushes with its full
  // gradient, at the cost of one more neighbour sweep per step.
  bool pressure_gradient_correction = false;
  // fluid_precision "single": the SPH force sum's pair terms in floats, eight neighbours at
  // a time (fluids/system_simd_single.cpp), where the vectorised force pass runs.
  bool single_precision_forces = false;
};

// FLUIDS v.2 "wave pool": one wall of the domain oscillates sinusoidally.
struct WallMotion {
  int axis = 0;             // 0 x, 1 y, 2 z
  bool max_side = false;    // false: the min wall moves, true: the max wall
  Real amplitude = 0;       // scene units
  Real frequency = 0;       // Hz
  Real start_time = 0;      // s
};

struct DomainSettings {
  Vec3 min = Vec3::Zero(), max = Vec3::Ones();  // scene units
  Real wall_stiffness = 20000;                  // 1/s^2 (acceleration per metre of penetration)
  Real wall_damping = 256;                      // 1/s
  Real floor_slope = 0;                         // FLUIDS "tumbler": floor z = min.z + slope (x - min.x)
  std::optional<WallMotion> wall_motion;
  // Mirror boundary: particles within h of a wall also see the mirror images of their
  // neighbours across it in density, pressure and viscosity, so fluid at a wall has full
  // kernel support (no density deficit, no clumping against the wall). The penalty spring
  // stays on as the contact backstop.
  bool mirror = true;
};

struct MaterialDesc {
  std::string name;
  std::string kind;       // "fluid", later "elastic", ...
  nlohmann::json params;  // validated by the kind's schema, defaults filled in
};

// A body fills a shape with particles on a cubic lattice (particles at cell centres, half a
// spacing in from each face of the shape's bounding box), or loads a particle file.
struct BodyDesc {
  std::string name;
  std::string material;
  std::optional<Shape> shape;          // filled shape, or
  std::string particle_file;           // resolved path of a CSV or PLY file (scene units)
  Real spacing = 1;                    // scene units
  Real jitter = 0;                     // fraction of the spacing, uniform in [-j/2, j/2] per axis
  Vec3 velocity = Vec3::Zero();        // initial, m/s
};

// Reassigns the material of the particles inside and/or sets per-particle attributes on them
// (e.g. "rigidity", "tear_threshold": the maps a material's consumer reads, overriding the
// material's value, as a particle file's columns of the same names do), in scene order.
struct RegionDesc {
  Shape shape;
  std::string material;                         // "" keeps the material
  std::vector<std::pair<std::string, Real>> attributes;
};

struct FixedDesc {
  Shape shape;
};

struct Keyframe {
  Real time = 0;                 // s
  Vec3 offset = Vec3::Zero();    // scene units, displacement from the start position
};

// Kinematic handle: the particles inside `shape` at the start follow the path (piecewise
// linear between keyframes, held after the last).
struct HandleDesc {
  std::string name;
  Shape shape;
  std::vector<Keyframe> path;
};

struct ColliderDesc {
  enum class Type { Plane, Box, Sphere, Capsule };
  std::string name;                             // stats.csv columns NAME_fx, NAME_fy, NAME_fz
  Type type = Type::Plane;
  Vec3 point = Vec3::Zero(), normal{0, 0, 1};   // plane: particles stay on the normal side
  Vec3 min = Vec3::Zero(), max = Vec3::Zero();  // box (solid)
  Vec3 center = Vec3::Zero();                   // sphere
  Vec3 a = Vec3::Zero(), b = Vec3::Zero();      // capsule
  Real radius = 0;
  Real friction = 0;                            // Coulomb coefficient
  std::optional<Real> stiffness, damping;       // default: the domain's wall values
  // Asperity height (scene units): solid particles rest this far off the surface while fluid
  // particles flow between the asperities down to the surface itself, so water can wet the
  // underside of a body resting on it. A resolved film needs about h (docs/validation.md).
  Real roughness = 0;
};

struct EmitterDesc {
  std::string material;
  Vec3 position = Vec3::Zero();    // scene units
  Vec3 direction{1, 0, 0};         // unit after parsing
  Real spread = 0;                 // degrees: half-angle of the emission cone
  Real rate = 0;                   // particles per second
  Real speed = 0;                  // m/s
  Real spacing = 1;                // scene units: sets the mass of emitted particles
  Real radius = 0;                 // scene units: particles leave from a disk of this radius
                                   // across the direction (0: one spacing)
  Real start = 0;                  // s
  std::optional<Real> stop;        // s
};

struct DrainDesc {
  Shape shape;
};

struct ProbeDesc {
  std::string name;
  Vec3 point = Vec3::Zero();  // follows the particle nearest this point at the start
};

// A scheduled cut: one fracture disk inserted at `time` (the tearing subsystem grows it over
// `growth_steps` steps, as it does a crack).
struct CutDesc {
  std::string name;                  // tears.csv "source"
  Real time = 0;                     // s
  Vec3 center = Vec3::Zero();        // scene units
  Vec3 axis{0, 0, 1};                // unit normal of the cut plane
  Real radius = 0;                   // scene units
  Real rigidity = 1;                 // gamma
  int growth_steps = 6;
};

// A cut path: a blade swept along a polyline from `start` to `end` at constant speed,
// cutting into `depth`; disks at every `spacing` of arc length, each in the plane spanned by
// the path's tangent and the depth direction (a scalpel stroke, a keyframed tear seam).
struct CutPathDesc {
  std::string name;
  Real start = 0, end = 0;           // s
  std::vector<Vec3> points;          // scene units, at least two
  Vec3 depth{0, 0, -1};              // unit: the direction the blade goes into the body
  Real radius = 0;                   // scene units
  Real rigidity = 1;
  Real spacing = 0;                  // scene units of arc length between disks (0: radius / 2)
  int growth_steps = 6;
};

struct OutputSettings {
  int every = 10;              // steps between frames
  std::string format = "vtp";  // vtp | ply | both
};

struct Scene {
  std::string name;
  std::string source_path;   // file it was read from ("" if built in code)
  nlohmann::json resolved;   // the scene after --set and defaults: written as DIR/scene.json
  Units units;
  SolverSettings solver;
  DomainSettings domain;
  std::vector<MaterialDesc> materials;
  std::vector<BodyDesc> bodies;
  std::vector<RegionDesc> regions;
  std::vector<FixedDesc> fixed;
  std::vector<HandleDesc> handles;
  std::vector<ColliderDesc> colliders;
  std::vector<EmitterDesc> emitters;
  std::vector<DrainDesc> drains;
  std::vector<ProbeDesc> probes;
  std::vector<CutDesc> cuts;
  std::vector<CutPathDesc> cut_paths;
  OutputSettings output;

  int material_index(const std::string& name) const;  // -1 if absent
};

}  // namespace sph
