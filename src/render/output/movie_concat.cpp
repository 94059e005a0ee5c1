#include "render/output/movie_concat.hpp"

#include "render/output/av_error.hpp"

#include "io/atomic_file.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cstring>
#include <system_error>

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
}

namespace gpf::render {

namespace {

[[noreturn]] void fail(const std::filesystem::path& path, const std::string& what, int code) {
  throw MovieError(fmt::format("{}: {}: {}", path.string(), what, av_error(code)));
}

struct Input {
  AVFormatContext* format = nullptr;
  ~Input() { avformat_close_input(&format); }
};

struct Output {
  AVFormatContext* format = nullptr;
  std::filesystem::path temp;
  bool done = false;
  ~Output() {
    if (format) {
      if (format->pb) avio_closep(&format->pb);
      avformat_free_context(format);
    }
    if (!done) {
      std::error_code ignored;
      std::filesystem::remove(temp, ignored);
    }
  }
};

// The part's only video stream (MovieWriter writes one), checked against the first part's.
AVStream* open_part(const std::filesystem::path& path, Input& in, const AVCodecParameters* first) {
  // The timestamps as stored: the edit list that hides the B-frame delay at the start of each
  // part would otherwise make the demuxer drop or re-time the first packets.
  AVDictionary* options = nullptr;
  av_dict_set(&options, "ignore_editlist", "1", 0);
  int rc = avformat_open_input(&in.format, path.c_str(), nullptr, &options);
  av_dict_free(&options);
  if (rc < 0) fail(path, "cannot open a part of the movie", rc);
  rc = avformat_find_stream_info(in.format, nullptr);
  if (rc < 0) fail(path, "cannot read a part of the movie", rc);
  if (in.format->nb_streams != 1 ||
      in.format->streams[0]->codecpar->codec_type != AVMEDIA_TYPE_VIDEO)
    throw MovieError(
        fmt::format("{}: not a movie part written by gpf (one video stream)", path.string()));
  AVStream* s = in.format->streams[0];
  const AVCodecParameters* p = s->codecpar;
  // Copying packets is only valid if every part's decoder setup (H.264 SPS/PPS in the
  // extradata) is the first part's: the same encoder with the same settings.
  if (first && (p->codec_id != first->codec_id || p->width != first->width ||
                p->height != first->height || p->extradata_size != first->extradata_size ||
                (p->extradata_size > 0 &&
                 std::memcmp(p->extradata, first->extradata, std::size_t(p->extradata_size)))))
    throw MovieError(fmt::format(
        "{}: encoded with other settings than the movie's first part (codec, size, crf or "
        "preset changed?), so the parts cannot be joined",
        path.string()));
  return s;
}

}  // namespace

long concatenate_movies(const std::vector<std::filesystem::path>& parts,
                        const std::filesystem::path& out, int fps) {
  if (fps <= 0) throw MovieError(fmt::format("{}: fps must be positive", out.string()));
  if (parts.empty())
    throw MovieError(fmt::format("{}: no frames to make a movie of", out.string()));
  long frames = 0;
  if (parts.size() == 1) {
    Input in;
    AVStream* s = open_part(parts[0], in, nullptr);
    frames = long(s->nb_frames);
    std::error_code ec;
    std::filesystem::rename(parts[0], out, ec);
    if (ec)
      throw MovieError(fmt::format("{}: cannot rename {} into place: {}", out.string(),
                                   parts[0].string(), ec.message()));
    return frames;
  }

  Output o;
  o.temp = out;
  o.temp += ".part";
  int rc = avformat_alloc_output_context2(&o.format, nullptr, "mp4", o.temp.c_str());
  if (rc < 0 || !o.format) fail(out, "cannot set up an MP4 file", rc < 0 ? rc : AVERROR(ENOMEM));
  AVStream* os = avformat_new_stream(o.format, nullptr);
  if (!os) fail(out, "cannot set up an MP4 file", AVERROR(ENOMEM));
  AVPacket* packet = av_packet_alloc();
  if (!packet) fail(out, "cannot set up an MP4 file", AVERROR(ENOMEM));
  struct PacketGuard {
    AVPacket*& p;
    ~PacketGuard() { av_packet_free(&p); }
  } packet_guard{packet};

  const AVRational frame_rate{fps, 1};
  // Stored, a part's decode times start at 0 and its first (key) frame is shown shift_k later,
  // the encoder's reordering delay, which differs between parts (a short part has none).
  // Presentation times are moved so that each part's first frame starts where the previous part
  // ended; decode times are moved by one delay for all parts, the largest, which keeps them
  // increasing across the joins and never after their presentation times.
  std::vector<std::int64_t> shift(parts.size(), 0);  // in frame periods' time base 1/(fps*1000)
  const AVRational fine{1, fps * 1000};
  std::int64_t delay = 0;
  for (std::size_t k = 0; k < parts.size(); ++k) {
    Input in;
    AVStream* is = open_part(parts[k], in, nullptr);
    rc = av_read_frame(in.format, packet);
    if (rc < 0) fail(parts[k], "cannot read a part of the movie", rc);
    if (packet->pts == AV_NOPTS_VALUE)
      throw MovieError(fmt::format("{}: a frame without a timestamp", parts[k].string()));
    shift[k] = av_rescale_q(packet->pts, is->time_base, fine);
    delay = std::max(delay, shift[k]);
    av_packet_unref(packet);
  }
  std::int64_t offset = 0;  // where the current part starts, in the time base `fine`
  for (std::size_t k = 0; k < parts.size(); ++k) {
    Input in;
    AVStream* is = open_part(parts[k], in, k == 0 ? nullptr : os->codecpar);
    if (k == 0) {
      rc = avcodec_parameters_copy(os->codecpar, is->codecpar);
      if (rc < 0) fail(out, "cannot set the stream parameters", rc);
      os->codecpar->codec_tag = 0;
      os->time_base = av_inv_q(frame_rate);
      os->avg_frame_rate = frame_rate;
      try {
        remove_stale_file(o.temp);  // as MovieWriter: never through a link
      } catch (const std::runtime_error& e) {
        throw MovieError(e.what());
      }
      rc = avio_open(&o.format->pb, o.temp.c_str(), AVIO_FLAG_WRITE);
      if (rc < 0) fail(out, "cannot open for writing", rc);
      AVDictionary* options = nullptr;
      av_dict_set(&options, "movflags", "+faststart", 0);
      rc = avformat_write_header(o.format, &options);
      av_dict_free(&options);
      if (rc < 0) fail(out, "cannot write the MP4 header", rc);
    }
    long part_frames = 0;
    while ((rc = av_read_frame(in.format, packet)) >= 0) {
      if (packet->pts == AV_NOPTS_VALUE || packet->dts == AV_NOPTS_VALUE)
        throw MovieError(fmt::format("{}: a frame without a timestamp", parts[k].string()));
      packet->pts = av_rescale_q(packet->pts, is->time_base, fine) - shift[k] + offset;
      packet->dts = av_rescale_q(packet->dts, is->time_base, fine) - delay + offset;
      packet->duration = av_rescale_q(1, av_inv_q(frame_rate), fine);
      av_packet_rescale_ts(packet, fine, os->time_base);
      packet->stream_index = 0;
      packet->pos = -1;
      ++part_frames;
      rc = av_interleaved_write_frame(o.format, packet);
      if (rc < 0) fail(out, fmt::format("cannot copy the frames of {}", parts[k].string()), rc);
    }
    if (rc != AVERROR_EOF) fail(parts[k], "cannot read a part of the movie", rc);
    // One packet per frame: the next part starts part_frames frames later.
    offset += av_rescale_q(part_frames, av_inv_q(frame_rate), fine);
    frames += part_frames;
  }
  rc = av_write_trailer(o.format);
  if (rc < 0) fail(out, "writing the MP4 trailer failed", rc);
  rc = avio_closep(&o.format->pb);
  if (rc < 0) fail(out, "closing the file failed", rc);
  std::error_code ec;
  std::filesystem::rename(o.temp, out, ec);
  if (ec) throw MovieError(fmt::format("{}: cannot rename the movie into place", out.string()));
  o.done = true;
  return frames;
}

}  // namespace gpf::render
