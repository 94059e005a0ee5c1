#pragma once
// Whole-file writes that never leave a half-written file behind: readers see either the old
// contents or the new ones, also after a crash or a full disk.
#include <filesystem>
#include <string_view>

namespace gpf {

// Writes contents to a temporary file in the same directory, flushes it to disk and renames it
// over path. Throws std::runtime_error naming path if any step fails (the temporary is removed).
void write_file_atomically(const std::filesystem::path& path, std::string_view contents);

}  // namespace gpf
