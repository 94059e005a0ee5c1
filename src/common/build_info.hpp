#pragma once
// The identity of this build: gpf's version and the git commit of its sources, the last commit
// that changed src/, shaders/ or the build files ("<12 hex digits>", with "-dirty" when the work
// tree differed from it there; "unknown" outside a git checkout). Written into every run.h5 and summary.json, so that
// a result can be traced to the binary that made it. Defined in a file generated at build time
// (cmake/build_info.cmake).
#include <string_view>

namespace gpf {

std::string_view gpf_version();
std::string_view gpf_commit();

}  // namespace gpf
