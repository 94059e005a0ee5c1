#pragma once
// FFmpeg's text for an error code, for the messages of the movie writer and the part joiner.
#include <string>

extern "C" {
#include <libavutil/error.h>
}

namespace gpf::render {

inline std::string av_error(int code) {
  char text[AV_ERROR_MAX_STRING_SIZE] = {};
  av_strerror(code, text, sizeof text);
  return text;
}

}  // namespace gpf::render
