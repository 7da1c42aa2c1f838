#include <lz4frame.h>
#include <zstd.h>

#include <algorithm>

#include "internal.h"

namespace logs {

McapError::McapError(const std::string& file, uint64_t offset, const std::string& what)
    : std::runtime_error(file + ": byte " + std::to_string(offset) + ": " + what), file_(file), offset_(offset) {}

std::string_view compression_name(Compression c) {
  switch (c) {
    case Compression::zstd: return "zstd";
    case Compression::lz4: return "lz4";
    case Compression::none: break;
  }
  return "";
}

namespace detail {

Compressor::Compressor(Compression c, int level) : c_(c), level_(level) {
  if (c_ == Compression::zstd) {
    auto* cctx = ZSTD_createCCtx();
    ZSTD_CCtx_setParameter(cctx, ZSTD_c_compressionLevel, level_);
    ZSTD_CCtx_setParameter(cctx, ZSTD_c_checksumFlag, 0);  // the chunk CRC covers it
    ZSTD_CCtx_setParameter(cctx, ZSTD_c_nbWorkers, 0);     // one thread: byte-identical output
    zstd_ = cctx;
  }
}

Compressor::~Compressor() { ZSTD_freeCCtx(static_cast<ZSTD_CCtx*>(zstd_)); }

void Compressor::compress(std::span<const uint8_t> in, std::vector<uint8_t>& out) {
  if (c_ == Compression::zstd) {
    out.resize(ZSTD_compressBound(in.size()));
    const size_t n = ZSTD_compress2(static_cast<ZSTD_CCtx*>(zstd_), out.data(), out.size(), in.data(), in.size());
    if (ZSTD_isError(n)) throw std::runtime_error(std::string("zstd compression failed: ") + ZSTD_getErrorName(n));
    out.resize(n);
  } else if (c_ == Compression::lz4) {
    LZ4F_preferences_t prefs{};
    prefs.compressionLevel = level_;
    prefs.frameInfo.contentSize = in.size();
    prefs.frameInfo.blockSizeID = LZ4F_max4MB;
    out.resize(LZ4F_compressFrameBound(in.size(), &prefs));
    const size_t n = LZ4F_compressFrame(out.data(), out.size(), in.data(), in.size(), &prefs);
    if (LZ4F_isError(n)) throw std::runtime_error(std::string("lz4 compression failed: ") + LZ4F_getErrorName(n));
    out.resize(n);
  } else {
    out.assign(in.begin(), in.end());
  }
}

Decompressor::Decompressor() {}

Decompressor::~Decompressor() {
  ZSTD_freeDCtx(static_cast<ZSTD_DCtx*>(zstd_));
  if (lz4_) LZ4F_freeDecompressionContext(static_cast<LZ4F_dctx*>(lz4_));
}

namespace {

// One step of a streaming decoder: fills dst from src, returns whether the
// (last) frame is complete.
struct Step {
  size_t produced = 0, consumed = 0;
  bool frame_done = false;
};

// Drives a streaming decoder with an output buffer that grows with what is
// actually produced, never beyond `declared`: a forged size costs nothing
// until the data backs it, and a decoder that stops making progress ends
// the loop instead of spinning.
template <class StepFn>
void drive(StepFn step, std::span<const uint8_t> in, uint64_t declared, std::vector<uint8_t>& out,
           const std::string& file, uint64_t offset, const char* codec) {
  const uint64_t first = std::min<uint64_t>(declared, std::max<uint64_t>(1u << 16, uint64_t(in.size()) * 4));
  out.resize(first);
  size_t produced = 0, pos = 0;
  bool done = false;
  uint8_t probe = 0;
  for (;;) {
    if (pos == in.size() && done) break;
    uint8_t* dst;
    size_t cap;
    bool probing = false;
    if (produced == out.size() && out.size() < declared) {
      out.resize(std::min<uint64_t>(declared, uint64_t(out.size()) * 2));
    }
    if (produced < out.size()) {
      dst = out.data() + produced;
      cap = out.size() - produced;
    } else {
      dst = &probe;  // at the declared size: any further byte is an error
      cap = 1;
      probing = true;
    }
    const Step s = step(dst, cap, in.data() + pos, in.size() - pos);
    if (probing && s.produced) {
      throw McapError(file, offset, std::string(codec) + " data decompresses to more than the declared uncompressed size " +
                                        std::to_string(declared));
    }
    if (!probing) produced += s.produced;
    pos += s.consumed;
    done = s.frame_done;
    if (s.produced == 0 && s.consumed == 0 && !done) {
      throw McapError(file, offset, std::string(codec) + (pos == in.size() ? " data ends inside a frame (truncated chunk)"
                                                                           : " decoder made no progress (corrupt chunk)"));
    }
  }
  if (produced != declared) {
    throw McapError(file, offset, std::string(codec) + " data decompresses to " + std::to_string(produced) +
                                      " bytes, the chunk declares " + std::to_string(declared));
  }
  out.resize(produced);
}

}  // namespace

void Decompressor::decompress(Compression c, std::span<const uint8_t> in, uint64_t declared,
                              std::vector<uint8_t>& out, const std::string& file, uint64_t offset) {
  if (c == Compression::none) {
    if (in.size() != declared) {
      throw McapError(file, offset, "uncompressed chunk holds " + std::to_string(in.size()) +
                                        " bytes, declares " + std::to_string(declared));
    }
    out.assign(in.begin(), in.end());
    return;
  }
  if (c == Compression::zstd) {
    if (!zstd_) zstd_ = ZSTD_createDCtx();
    auto* d = static_cast<ZSTD_DCtx*>(zstd_);
    ZSTD_DCtx_reset(d, ZSTD_reset_session_only);
    ZSTD_DCtx_setParameter(d, ZSTD_d_windowLogMax, 27);  // refuse frames that want > 128 MiB of window
    drive(
        [&](uint8_t* dst, size_t cap, const uint8_t* src, size_t n) {
          ZSTD_outBuffer ob{dst, cap, 0};
          ZSTD_inBuffer ib{src, n, 0};
          const size_t r = ZSTD_decompressStream(d, &ob, &ib);
          if (ZSTD_isError(r)) throw McapError(file, offset, std::string("zstd: ") + ZSTD_getErrorName(r));
          return Step{ob.pos, ib.pos, r == 0};
        },
        in, declared, out, file, offset, "zstd");
    return;
  }
  if (!lz4_) {
    LZ4F_dctx* d = nullptr;
    const size_t r = LZ4F_createDecompressionContext(&d, LZ4F_VERSION);
    if (LZ4F_isError(r)) throw std::runtime_error("cannot create an lz4 decompression context");
    lz4_ = d;
  }
  auto* d = static_cast<LZ4F_dctx*>(lz4_);
  LZ4F_resetDecompressionContext(d);
  drive(
      [&](uint8_t* dst, size_t cap, const uint8_t* src, size_t n) {
        size_t dst_size = cap, src_size = n;
        const size_t r = LZ4F_decompress(d, dst, &dst_size, src, &src_size, nullptr);
        if (LZ4F_isError(r)) {
          LZ4F_resetDecompressionContext(d);
          throw McapError(file, offset, std::string("lz4: ") + LZ4F_getErrorName(r));
        }
        return Step{dst_size, src_size, r == 0};
      },
      in, declared, out, file, offset, "lz4");
}

}  // namespace detail
}  // namespace logs
