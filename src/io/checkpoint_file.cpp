#include "io/checkpoint_file.hpp"

#include <algorithm>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <vector>

#include "io/atomic_file.hpp"

namespace gpf {
namespace {

// The file's last 16 bytes: this tag and the FNV-1a hash of everything before it.
constexpr char kChecksumTag[] = "GPFSUM01";
constexpr std::size_t kTrailerBytes = 8 + sizeof(std::uint64_t);

constexpr std::uint64_t kFnvBasis = 0xcbf29ce484222325ULL;

std::uint64_t fnv1a(const char* data, std::size_t n, std::uint64_t h = kFnvBasis) {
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
  // Read from the file as the parts load, not copied into memory first: a checkpoint may be as
  // large as the run's state (many GB), and every size and offset is 64-bit.
  in_.open(path, std::ios::binary);
  if (!in_) throw std::runtime_error("no checkpoint to resume from");
  std::error_code ec;
  const std::uint64_t size = std::filesystem::file_size(path, ec);
  if (ec) throw std::runtime_error("cannot tell its size: " + ec.message());
  if (size < kTrailerBytes)
    throw std::runtime_error("truncated, or written by another version of gpf");
  // The trailer, then the checksum in blocks: a file cut short is refused at once, a damaged one
  // before any of it is restored.
  const std::uint64_t payload = size - kTrailerBytes;
  char trailer[kTrailerBytes];
  in_.seekg(std::streamoff(payload));
  in_.read(trailer, kTrailerBytes);
  if (std::uint64_t(in_.gcount()) != kTrailerBytes || std::memcmp(trailer, kChecksumTag, 8) != 0)
    throw std::runtime_error("truncated, or written by another version of gpf (its " +
                             std::to_string(size) + " bytes do not end in the checksum trailer)");
  in_.seekg(0);
  std::vector<char> block(std::size_t(1) << 20);
  std::uint64_t h = kFnvBasis;
  for (std::uint64_t done = 0; done < payload;) {
    const std::size_t n = std::size_t(std::min<std::uint64_t>(block.size(), payload - done));
    in_.read(block.data(), std::streamsize(n));
    if (std::uint64_t(in_.gcount()) != n)
      throw std::runtime_error("cannot read it whole: it ends after " +
                               std::to_string(done + std::uint64_t(in_.gcount())) + " of its " +
                               std::to_string(size) + " bytes");
    h = fnv1a(block.data(), n, h);
    done += n;
  }
  std::uint64_t sum = 0;
  std::memcpy(&sum, trailer + 8, sizeof sum);
  if (h != sum) throw std::runtime_error("the file is damaged (checksum mismatch)");
  in_.clear();
  in_.seekg(0);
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
