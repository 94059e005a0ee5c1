#pragma once
// The identity of this build: gpf's version and the git commit its sources were built from
// ("<12 hex digits>", with "-dirty" when src/, shaders/ or the build files differed from that
// commit; "unknown" outside a git checkout). Written into every run.h5 and summary.json, so that
// a result can be traced to the binary that made it. Defined in a file generated at build time
// (cmake/build_info.cmake).
#include <string_view>

namespace gpf {

std::string_view gpf_version();
std::string_view gpf_commit();

}  // namespace gpf
