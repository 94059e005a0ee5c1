#include "io/gsd_file.hpp"

#include <algorithm>
#include <cstring>
#include <stdexcept>

namespace gpf {
namespace {

constexpr std::uint64_t kMagic = 0x65DF65DF65DF65DFull;
constexpr std::size_t kHeaderBytes = 256, kEntryBytes = 32, kNameBlock = 64;

// Little-endian fields, whatever the machine: the GSD file layer stores its C structs as
// little-endian x86 writes them.
template <class T>
void put(std::string& out, T value) {
  for (std::size_t i = 0; i < sizeof(T); ++i)
    out.push_back(static_cast<char>((static_cast<std::uint64_t>(value) >> (8 * i)) & 0xff));
}

void put_text(std::string& out, const std::string& text, std::size_t bytes) {
  std::string field(bytes, '\0');
  std::memcpy(field.data(), text.data(), std::min(text.size(), bytes - 1));
  out += field;
}

std::size_t type_size(GsdType t) {
  switch (t) {
    case GsdType::uint8:
    case GsdType::int8:
      return 1;
    case GsdType::uint16:
    case GsdType::int16:
      return 2;
    case GsdType::uint32:
    case GsdType::int32:
    case GsdType::float32:
      return 4;
    case GsdType::uint64:
    case GsdType::int64:
    case GsdType::float64:
      return 8;
  }
  throw std::invalid_argument("GsdWriter: unknown chunk type");
}

}  // namespace

GsdWriter::GsdWriter(const std::filesystem::path& path, const std::string& application,
                     const std::string& schema, std::uint32_t schema_version)
    : file_(path), application_(application), schema_(schema), schema_version_(schema_version) {
  if (application.size() >= kNameBlock || schema.size() >= kNameBlock)
    throw std::invalid_argument("GsdWriter: application and schema names have at most 63 bytes");
  // A placeholder until close() knows where the index and the names are.
  file_.write(header(0, 0, 0, 0));
}

std::string GsdWriter::header(std::uint64_t index_location, std::uint64_t index_entries,
                              std::uint64_t namelist_location,
                              std::uint64_t namelist_entries) const {
  std::string h;
  h.reserve(kHeaderBytes);
  put<std::uint64_t>(h, kMagic);
  put<std::uint64_t>(h, index_location);
  put<std::uint64_t>(h, index_entries);
  put<std::uint64_t>(h, namelist_location);
  put<std::uint64_t>(h, namelist_entries);  // the name list's size in 64-byte blocks
  put<std::uint32_t>(h, schema_version_);
  put<std::uint32_t>(h, gsd_version(2, 0));
  put_text(h, application_, 64);
  put_text(h, schema_, 64);
  h.append(80, '\0');  // reserved
  return h;
}

void GsdWriter::write_chunk(const std::string& name, GsdType type, std::uint64_t N, std::uint32_t M,
                            const void* data) {
  if (name.empty() || name.find('\0') != std::string::npos)
    throw std::invalid_argument("GsdWriter: a chunk needs a name without NUL bytes");
  if (M == 0) throw std::invalid_argument("GsdWriter: chunk " + name + " has M = 0");
  auto it = ids_.find(name);
  if (it == ids_.end()) {
    if (names_.size() >= 0xffff) throw std::invalid_argument("GsdWriter: more than 65535 names");
    it = ids_.emplace(name, static_cast<std::uint16_t>(names_.size())).first;
    names_.push_back(name);
  }
  for (std::size_t k = frame_start_; k < index_.size(); ++k)
    if (index_[k].id == it->second)
      throw std::invalid_argument("GsdWriter: chunk " + name + " written twice in frame " +
                                  std::to_string(frame_));
  const std::size_t bytes = N * M * type_size(type);
  index_.push_back({frame_, N, static_cast<std::int64_t>(file_.size()), M, it->second, type});
  file_.write(std::string_view(static_cast<const char*>(data), bytes));
}

void GsdWriter::end_frame() {
  ++frame_;
  frame_start_ = index_.size();
}

void GsdWriter::close() {
  if (frame_start_ != index_.size())
    throw std::logic_error("GsdWriter: the last frame has chunks but was not ended");
  // Version 2 readers look chunks up in an index sorted by frame, then by name id.
  std::stable_sort(index_.begin(), index_.end(), [](const Entry& a, const Entry& b) {
    return a.frame != b.frame ? a.frame < b.frame : a.id < b.id;
  });
  std::string index;
  index.reserve((index_.size() + 1) * kEntryBytes);
  for (const Entry& e : index_) {
    put<std::uint64_t>(index, e.frame);
    put<std::uint64_t>(index, e.N);
    put<std::int64_t>(index, e.location);
    put<std::uint32_t>(index, e.M);
    put<std::uint16_t>(index, e.id);
    put<std::uint8_t>(index, static_cast<std::uint8_t>(e.type));
    put<std::uint8_t>(index, 0);  // flags, reserved
  }
  index.append(kEntryBytes, '\0');  // location 0 ends the index
  const std::uint64_t index_location = file_.size();
  file_.write(index);

  std::string names;
  for (const std::string& n : names_) names += n + '\0';
  // An empty name (a 0 byte at its start) ends the list; then zeros to a whole block.
  names.push_back('\0');
  names.append((kNameBlock - names.size() % kNameBlock) % kNameBlock, '\0');
  const std::uint64_t namelist_location = file_.size();
  file_.write(names);

  file_.write_at(
      0, header(index_location, index_.size() + 1, namelist_location, names.size() / kNameBlock));
  file_.commit();
}

}  // namespace gpf
