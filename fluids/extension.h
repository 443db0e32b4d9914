// Extension points of the unified step (DESIGN.md, "The step"). The elastic material and the
// tearing subsystem plug in here; the fluid system knows nothing else about them.
#pragma once

#include <limits>
#include <map>
#include <string>
#include <vector>

#include "common/memory_usage.h"
#include "common/state_io.h"
#include "common/types.h"

namespace sph {

class System;

// Per-frame numbers an extension reports (stats.csv columns, summary.json keys), e.g.
// "elastic_energy", "broken_pairs", "disks", "pieces".
using StatisticsMap = std::map<std::string, double>;

// What limits the adaptive step: the largest stable step of the present state, before the
// Courant number, and the criterion that sets it.
struct StepLimit {
  Real dt = std::numeric_limits<Real>::infinity();  // s
  std::string what = "none";                        // e.g. "sound speed of water", "elastic material jelly"
};

// A named per-particle array an extension adds to the frames (1 or 3 components).
struct ExtensionArray {
  std::string name;
  int components = 1;
  std::vector<double> values;  // size n * components, in particle order
};

class Extension {
 public:
  virtual ~Extension() = default;
  virtual std::string name() const = 0;
  // Whether this extension reads the system's neighbour lists (System::neighbours()). A
  // scene whose particles take no part in SPH pressure skips the search unless one does.
  virtual bool needs_neighbours() const { return false; }
  // Whether it queries the spatial hash (System::hash(), whose positions are within
  // System::hash_lag() of this step's). Where nothing reads the lists, the hash alone is
  // kept for it (a counting sort, redone once a particle has moved the lists' skin).
  virtual bool needs_hash() const { return false; }

  // Step 3 of DESIGN.md: after density and pressure (elastic: rotations, strain, stress).
  virtual void update_state(System&) {}
  // Step 4: topology changes (tearing: crack criterion, disks, visibility, pruning).
  virtual void update_topology(System&) {}
  // Step 5: add accelerations to particles().acceleration (after gravity and SPH forces,
  // before walls and colliders).
  virtual void accumulate_forces(System&) {}
  // The largest stable step of this extension's forces in the present state, before the
  // Courant number, and what sets it (the adaptive step, fluids/time_step.cpp: called every
  // step, so it returns a reference to a limit the extension keeps); the default, an
  // infinite step: no limit of its own.
  virtual const StepLimit& stable_step(const System&) const {
    static const StepLimit none;
    return none;
  }
  // The particle arrays changed: old_to_new[i] is the new index of old particle i, or -1 if
  // it is gone (drains). It is a full permutation when the system renumbers particles into
  // cell order (every few steps, for memory locality): extensions must remap every particle
  // index they store. After particles are appended (emitters) it is the identity over the
  // old particles, and `new_size` counts the new ones too.
  virtual void on_particles_changed(const std::vector<Index>& /*old_to_new*/, std::size_t /*new_size*/) {}

  // Checkpoints: everything the extension changes while the system steps (load_state is
  // called on an extension built from the same scene, after the system's own state). An
  // extension that keeps no such state needs neither.
  virtual void save_state(StateWriter&) const {}
  virtual void load_state(StateReader&) {}

  // The arrays the extension holds (System::memory_usage), named "<module>.<array>".
  virtual void add_memory_usage(MemoryUsage&) const {}

  virtual void add_statistics(const System&, StatisticsMap&) const {}
  virtual void add_frame_arrays(const System&, std::vector<ExtensionArray>&) const {}
};

}  // namespace sph
