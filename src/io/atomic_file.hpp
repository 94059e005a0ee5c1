#pragma once
// Whole-file writes that never leave a half-written file behind: readers see either the old
// contents or the new ones, also after a crash or a full disk.
#include <filesystem>
#include <string_view>

namespace gpf {

// Writes contents to a temporary file in the same directory, flushes it to disk and renames it
// over path. Throws std::runtime_error naming path if any step fails (the temporary is removed).
void write_file_atomically(const std::filesystem::path& path, std::string_view contents);

// open(2) that never follows a symbolic link in the last component (O_NOFOLLOW, O_CLOEXEC
// added): a link planted where gpf writes would otherwise make it write into the link's target.
// Returns the descriptor; throws std::runtime_error "cannot write <path>: <why>" (a link: "is a
// symbolic link, which gpf does not write through").
int open_no_follow(const std::filesystem::path& path, int flags, unsigned mode = 0666);

// Makes room for a file gpf is about to create under a name of its own (a temporary, a
// .partial): removes a regular file left there by an earlier, aborted write; throws
// std::runtime_error if a symbolic link or anything but a regular file is there.
void remove_stale_file(const std::filesystem::path& path);

}  // namespace gpf
