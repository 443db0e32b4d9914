// Version, git commit, compiler and flags of this build (`sph --version`, summary.json).
#pragma once

#include <nlohmann/json.hpp>
#include <string>

namespace sph {

nlohmann::json build_info();
std::string version_text();

}  // namespace sph
