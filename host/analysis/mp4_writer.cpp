#include "host/analysis/mp4_writer.h"

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/imgutils.h>
#include <libavutil/opt.h>
#include <libswscale/swscale.h>
}

#include "host/core/error.h"
#include "host/io/file_io.h"

namespace closeup {

namespace {

const AVCodec* h264_encoder() {
  av_log_set_level(AV_LOG_QUIET);  // errors come back as return codes, said once as an Error
  if (const AVCodec* c = avcodec_find_encoder_by_name("libx264")) return c;
  return avcodec_find_encoder(AV_CODEC_ID_H264);
}

std::string av_error(int code) {
  char buf[AV_ERROR_MAX_STRING_SIZE] = {0};
  av_strerror(code, buf, sizeof buf);
  return buf;
}

// Everything one MP4 needs, freed in any case.
struct Mp4 {
  AVFormatContext* format = nullptr;
  AVCodecContext* codec = nullptr;
  AVFrame* frame = nullptr;
  AVPacket* packet = nullptr;
  SwsContext* sws = nullptr;
  AVStream* stream = nullptr;
  ~Mp4() {
    sws_freeContext(sws);
    av_packet_free(&packet);
    av_frame_free(&frame);
    avcodec_free_context(&codec);
    if (format && format->pb) avio_closep(&format->pb);
    avformat_free_context(format);
  }
};

void ok(int code, const std::string& path, const char* what) {
  if (code < 0) throw Error(ErrorKind::File, path, std::string(what) + ": " + av_error(code));
}

// Sends one frame (nullptr: the end) and writes the packets that come out.
void encode(Mp4& m, const AVFrame* frame, const std::string& path) {
  ok(avcodec_send_frame(m.codec, frame), path, "encoding");
  while (true) {
    const int r = avcodec_receive_packet(m.codec, m.packet);
    if (r == AVERROR(EAGAIN) || r == AVERROR_EOF) return;
    ok(r, path, "encoding");
    av_packet_rescale_ts(m.packet, m.codec->time_base, m.stream->time_base);
    m.packet->stream_index = m.stream->index;
    ok(av_interleaved_write_frame(m.format, m.packet), path, "writing");
  }
}

void open_encoder(Mp4& m, const AVCodec* codec, int w, int h, int fps, const std::string& path) {
  m.stream = avformat_new_stream(m.format, nullptr);
  m.codec = avcodec_alloc_context3(codec);
  if (!m.stream || !m.codec) throw Error(path + ": out of memory for the encoder");
  m.codec->width = w;
  m.codec->height = h;
  m.codec->time_base = AVRational{1, fps};
  m.codec->framerate = AVRational{fps, 1};
  m.codec->pix_fmt = AV_PIX_FMT_YUV420P;
  m.codec->gop_size = fps;
  m.codec->color_range = AVCOL_RANGE_MPEG;
  if (m.format->oformat->flags & AVFMT_GLOBALHEADER) m.codec->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
  // Near-lossless for fine text and thin lines (libx264's options; others ignore them).
  av_opt_set(m.codec->priv_data, "preset", "medium", 0);
  av_opt_set(m.codec->priv_data, "crf", "18", 0);
  ok(avcodec_open2(m.codec, codec, nullptr), path, std::string("opening ").append(codec->name).c_str());
  ok(avcodec_parameters_from_context(m.stream->codecpar, m.codec), path, "the stream's parameters");
  m.stream->time_base = m.codec->time_base;
}

}  // namespace

void check_h264_encoder(const std::string& path) {
  if (!h264_encoder())
    throw Error(path + ": this libavcodec has no H.264 encoder (Debian's links libx264: install libavcodec59); "
                       "write the cine as .gif instead");
}

void write_mp4(const std::string& path, int width, int height, const std::vector<std::vector<uint8_t>>& frames,
               int fps) {
  check_h264_encoder(path);
  const int w = width & ~1, h = height & ~1;
  if (w < 2 || h < 2) throw Error(path + ": an H.264 frame needs at least 2x2 pixels");
  AtomicPath tmp(path);
  Mp4 m;
  ok(avformat_alloc_output_context2(&m.format, nullptr, "mp4", tmp.temp().c_str()), path, "the MP4 muxer");
  open_encoder(m, h264_encoder(), w, h, fps, path);
  ok(avio_open(&m.format->pb, tmp.temp().c_str(), AVIO_FLAG_WRITE), path, "cannot write");
  AVDictionary* opts = nullptr;
  av_dict_set(&opts, "movflags", "+faststart", 0);
  const int header = avformat_write_header(m.format, &opts);
  av_dict_free(&opts);
  ok(header, path, "the MP4 header");
  m.frame = av_frame_alloc();
  m.packet = av_packet_alloc();
  m.sws = sws_getContext(w, h, AV_PIX_FMT_RGBA, w, h, AV_PIX_FMT_YUV420P, SWS_BICUBIC, nullptr, nullptr, nullptr);
  if (!m.frame || !m.packet || !m.sws) throw Error(path + ": out of memory for the encoder");
  m.frame->format = AV_PIX_FMT_YUV420P;
  m.frame->width = w;
  m.frame->height = h;
  ok(av_frame_get_buffer(m.frame, 0), path, "a frame buffer");
  for (size_t i = 0; i < frames.size(); ++i) {
    ok(av_frame_make_writable(m.frame), path, "a frame buffer");
    const uint8_t* src[4] = {frames[i].data(), nullptr, nullptr, nullptr};
    const int stride[4] = {4 * width, 0, 0, 0};
    sws_scale(m.sws, src, stride, 0, h, m.frame->data, m.frame->linesize);
    m.frame->pts = int64_t(i);
    encode(m, m.frame, path);
  }
  encode(m, nullptr, path);
  ok(av_write_trailer(m.format), path, "the MP4 index");
  ok(avio_closep(&m.format->pb), path, "closing");
  tmp.commit();
}

}  // namespace closeup
