#pragma once
// Joins MP4 movies written by MovieWriter with the same size, frame rate and encoder settings
// into one, without re-encoding: the packets are copied and their timestamps shifted so that
// each part starts where the previous one ended. Each part starts with a key frame (a fresh
// encoder), so the joined stream decodes like one. Used for a run's movie, which is written in
// parts that end at checkpoints, so that a resumed run keeps the frames it drew before.
#include <filesystem>
#include <vector>

#include "render/output/movie_writer.hpp"

namespace gpf::render {

// Writes parts, in order, into out at fps frames per second (temporary name, then renamed; moov
// at the front). A single part is renamed, not copied. Throws MovieError naming the part that
// cannot be read or does not match the first one (codec, size, codec headers). Returns the
// number of frames.
long concatenate_movies(const std::vector<std::filesystem::path>& parts,
                        const std::filesystem::path& out, int fps);

}  // namespace gpf::render
