#include "io/checkpoint_file.hpp"

#include <cstring>
#include <fstream>
#include <iterator>
#include <stdexcept>

#include "io/atomic_file.hpp"

namespace gpf {
namespace {

// The file's last 16 bytes: this tag and the FNV-1a hash of everything before it.
constexpr char kChecksumTag[] = "GPFSUM01";
constexpr std::size_t kTrailerBytes = 8 + sizeof(std::uint64_t);

std::uint64_t fnv1a(const char* data, std::size_t n) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (std::size_t k = 0; k < n; ++k)
    h = (h ^ static_cast<unsigned char>(data[k])) * 0x100000001b3ULL;
  return h;
}

void put_string(ArchiveWriter& w, const std::string& s) {
  w.put(std::vector<char>(s.begin(), s.end()));
}

std::string get_string(ArchiveReader& r) {
  std::vector<char> v;
  r.get(v);
  return std::string(v.begin(), v.end());
}

}  // namespace

void write_checkpoint(const std::filesystem::path& path, const CheckpointHeader& header,
                      const std::function<void(std::ostream&, ArchiveWriter&)>& body) {
  std::ostringstream bytes;
  ArchiveWriter w(bytes);
  w.tag("GPFCHECK");
  w.put(kCheckpointVersion);
  put_string(w, header.scene_text);
  put_string(w, header.scene_path);
  w.put(std::uint64_t(header.overrides.size()));
  for (const auto& o : header.overrides) put_string(w, o);
  put_string(w, header.command_line);
  put_string(w, header.run_id);
  body(bytes, w);
  w.tag("GPFCKEND");
  std::string file = std::move(bytes).str();  // no copy of a state that may be 100s of MB
  const std::uint64_t sum = fnv1a(file.data(), file.size());
  file.append(kChecksumTag, 8);
  file.append(reinterpret_cast<const char*>(&sum), sizeof sum);
  write_file_atomically(path, file);
}

CheckpointReader::CheckpointReader(const std::filesystem::path& path) {
  std::ifstream file(path, std::ios::binary);
  if (!file) throw std::runtime_error("no checkpoint to resume from");
  std::string bytes((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
  if (bytes.size() < kTrailerBytes ||
      bytes.compare(bytes.size() - kTrailerBytes, 8, kChecksumTag, 8) != 0)
    throw std::runtime_error("truncated, or written by another version of gpf");
  std::uint64_t sum = 0;
  std::memcpy(&sum, bytes.data() + bytes.size() - sizeof sum, sizeof sum);
  bytes.resize(bytes.size() - kTrailerBytes);
  if (fnv1a(bytes.data(), bytes.size()) != sum)
    throw std::runtime_error("the file is damaged (checksum mismatch)");
  in_.str(std::move(bytes));
  archive_.expect("GPFCHECK");
  std::uint32_t version = 0;
  archive_.get(version);
  if (version != kCheckpointVersion) throw std::runtime_error("written by another version of gpf");
  header_.scene_text = get_string(archive_);
  header_.scene_path = get_string(archive_);
  std::uint64_t n_overrides = 0;
  archive_.get(n_overrides);
  for (std::uint64_t k = 0; k < n_overrides && k < 100000; ++k)
    header_.overrides.push_back(get_string(archive_));
  header_.command_line = get_string(archive_);
  header_.run_id = get_string(archive_);
}

}  // namespace gpf
