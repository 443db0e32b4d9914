// The benchmark cases of `make bench` (sph_bench), one registration function per file.
#pragma once

namespace sph_bench {
void register_dam_break_cases();  // dam_break_bench.cpp
void register_tearing_cases();    // tearing_bench.cpp
}  // namespace sph_bench
