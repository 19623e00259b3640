// Reports (host/analysis/report.h, `closeup report`): on a DICOM PET series
// with patient and study identifiers, the PDF holds the identifiers and the
// closeups' table (read back with poppler's pdftotext), and the Secondary
// Capture reads back with GDCM and with pydicom with the source study's
// identifiers, a new series, the session text and the rendered frame's pixels
// (compared with `closeup render` of the same session). Without identifiers
// nothing is made up.
#include <gtest/gtest.h>
#include <unistd.h>

#include <gdcmAttribute.h>
#include <gdcmImageReader.h>
#include <gdcmWriter.h>

#include <OpenImageIO/imageio.h>
#include <gif_lib.h>
extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libswscale/swscale.h>
}

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "host/analysis/report.h"
#include "host/core/error.h"
#include "host/app/cli.h"
#include "host/io/image_io.h"
#include "host/scene/session.h"
#include "host/frame/scene_volumes.h"
#include "tests/dicom_writer.h"

namespace closeup {
namespace {

namespace fs = std::filesystem;

constexpr const char* kStudyUid = "1.2.826.0.1.3680043.2.1125.66.7";
constexpr const char* kSeriesUid = "1.2.826.0.1.3680043.2.1125.77.7";

using closeup_test::put;  // tests/dicom_writer.h
using closeup_test::put_us;

// A 24x24x16 PET series (4 mm voxels, Units GML: the values are SUV) with a
// ball of SUV 5 in a background of 1.
void write_pet_series(const fs::path& dir) {
  fs::create_directories(dir);
  const int n = 24, nz = 16;
  for (int k = 0; k < nz; ++k) {
    gdcm::Writer w;
    w.SetFileName((dir / ("slice" + std::to_string(100 + k) + ".dcm")).string().c_str());
    gdcm::DataSet& ds = w.GetFile().GetDataSet();
    put(ds, 0x0008, 0x0016, gdcm::VR::UI, "1.2.840.10008.5.1.4.1.1.128");
    put(ds, 0x0008, 0x0018, gdcm::VR::UI, "1.2.826.0.1.3680043.2.1125.88." + std::to_string(k + 1));
    put(ds, 0x0008, 0x0060, gdcm::VR::CS, "PT");
    put(ds, 0x0010, 0x0010, gdcm::VR::PN, "Doe^Jane");
    put(ds, 0x0010, 0x0020, gdcm::VR::LO, "P-0042");
    put(ds, 0x0010, 0x0030, gdcm::VR::DA, "19600229");
    put(ds, 0x0010, 0x0040, gdcm::VR::CS, "F");
    put(ds, 0x0008, 0x0020, gdcm::VR::DA, "20240131");
    put(ds, 0x0008, 0x0050, gdcm::VR::SH, "ACC123");
    put(ds, 0x0008, 0x1030, gdcm::VR::LO, "PET whole body");
    put(ds, 0x0020, 0x000d, gdcm::VR::UI, kStudyUid);
    put(ds, 0x0020, 0x000e, gdcm::VR::UI, kSeriesUid);
    put(ds, 0x0020, 0x0013, gdcm::VR::IS, std::to_string(k + 1));
    put(ds, 0x0020, 0x0032, gdcm::VR::DS, "-46\\-46\\" + std::to_string(-30 + 4 * k));
    put(ds, 0x0020, 0x0037, gdcm::VR::DS, "1\\0\\0\\0\\1\\0");
    put(ds, 0x0028, 0x0030, gdcm::VR::DS, "4\\4");
    put(ds, 0x0054, 0x1001, gdcm::VR::CS, "GML");
    put_us(ds, 0x0028, 0x0002, 1);
    put(ds, 0x0028, 0x0004, gdcm::VR::CS, "MONOCHROME2");
    put_us(ds, 0x0028, 0x0010, n);
    put_us(ds, 0x0028, 0x0011, n);
    put_us(ds, 0x0028, 0x0100, 16);
    put_us(ds, 0x0028, 0x0101, 16);
    put_us(ds, 0x0028, 0x0102, 15);
    put_us(ds, 0x0028, 0x0103, 1);
    put(ds, 0x0028, 0x1053, gdcm::VR::DS, "0.01");
    put(ds, 0x0028, 0x1052, gdcm::VR::DS, "0");
    std::vector<int16_t> px(size_t(n) * n);
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        // LPS position of the voxel centre; the ball about LPS (0, 0, 0), radius 12 mm.
        const glm::dvec3 p(-46 + 4 * i, -46 + 4 * j, -30 + 4 * k);
        px[size_t(j) * n + i] = int16_t(glm::length(p - glm::dvec3(-2, -2, 2)) <= 12.0 ? 500 : 100);
      }
    gdcm::DataElement pd(gdcm::Tag(0x7fe0, 0x0010));
    pd.SetVR(gdcm::VR::OW);
    pd.SetByteValue(reinterpret_cast<const char*>(px.data()), uint32_t(px.size() * 2));
    ds.Replace(pd);
    w.GetFile().GetHeader().SetDataSetTransferSyntax(gdcm::TransferSyntax::ExplicitVRLittleEndian);
    ASSERT_TRUE(w.Write());
  }
}

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

int cli(std::vector<std::string> args) {
  std::vector<char*> argv;
  for (std::string& s : args) argv.push_back(s.data());
  return run_cli(int(argv.size()), argv.data());
}

struct TempDir {
  fs::path path = fs::temp_directory_path() / ("closeup_report_" + std::to_string(::getpid()));
  TempDir() { fs::create_directories(path); }
  ~TempDir() { fs::remove_all(path); }
};

TEST(Report, PdfAndSecondaryCaptureCarryTheStudyAndTheFrame) {
  TempDir tmp;
  write_pet_series(tmp.path / "pet");
  const fs::path session = tmp.path / "s.session.json";
  {
    std::ofstream f(session);
    f << R"({"closeup_session": 1, "image": {"width": 160, "height": 128},
      "volumes": [{"name": "PET", "path": "pet", "modality": "PT"}],
      "overview": {"reference": "PET"},
      "closeups": [{"kind": "3d", "volumes": ["PET"], "style": "mip", "center_mm": [2, 2, 2], "size_mm": 40,
                    "annotation": "ball lesion"}]})";
  }
  const fs::path pdf = tmp.path / "r.pdf", dcm = tmp.path / "r.dcm", png = tmp.path / "f.png";
  ASSERT_EQ(cli({"closeup", "report", session.string(), "--out", pdf.string(), "--dicom", dcm.string()}), 0);
  ASSERT_EQ(cli({"closeup", "render", session.string(), "--out", png.string()}), 0);

  // The PDF's text: identifiers and the table, the figures as measured.
  const fs::path txt = tmp.path / "r.txt";
  ASSERT_EQ(std::system(("pdftotext -layout '" + pdf.string() + "' '" + txt.string() + "'").c_str()), 0);
  const std::string text = slurp(txt);
  for (const char* s : {"Doe^Jane", "P-0042", "ACC123", "20240131", "PET whole body", kStudyUid, "Closeups", "SUVmax",
                        "MTV ml", "ball lesion"})
    EXPECT_NE(text.find(s), std::string::npos) << s << " in\n" << text;
  // Row 0: a 3D PET MIP whose SUVmax is the ball's SUV 5 (stored 500 x 0.01).
  EXPECT_NE(text.find("0   3d   PT"), std::string::npos) << text;
  EXPECT_NE(text.find("mip"), std::string::npos);
  EXPECT_NE(text.find("5.0"), std::string::npos);
  EXPECT_EQ(text.find("not known"), std::string::npos);

  // GDCM reads the Secondary Capture back.
  gdcm::ImageReader r;
  r.SetFileName(dcm.string().c_str());
  ASSERT_TRUE(r.Read());
  const gdcm::DataSet& ds = r.GetFile().GetDataSet();
  auto str = [&](uint16_t g, uint16_t e) {
    const gdcm::DataElement& de = ds.GetDataElement(gdcm::Tag(g, e));
    const gdcm::ByteValue* bv = de.GetByteValue();
    std::string s = bv ? std::string(bv->GetPointer(), bv->GetLength()) : "";
    while (!s.empty() && (s.back() == ' ' || s.back() == '\0')) s.pop_back();
    return s;
  };
  EXPECT_EQ(str(0x0008, 0x0016), "1.2.840.10008.5.1.4.1.1.7");
  EXPECT_EQ(str(0x0010, 0x0010), "Doe^Jane");
  EXPECT_EQ(str(0x0010, 0x0020), "P-0042");
  EXPECT_EQ(str(0x0020, 0x000d), kStudyUid);
  EXPECT_EQ(str(0x0008, 0x0050), "ACC123");
  const std::string series = str(0x0020, 0x000e);
  EXPECT_FALSE(series.empty());
  EXPECT_NE(series, kSeriesUid);
  EXPECT_EQ(str(0x0020, 0x4000), slurp(session));
  const gdcm::Image& im = r.GetImage();
  ASSERT_EQ(im.GetDimension(0), 160u);
  ASSERT_EQ(im.GetDimension(1), 128u);
  std::vector<char> px(im.GetBufferLength());
  ASSERT_TRUE(im.GetBuffer(px.data()));
  ASSERT_EQ(px.size(), size_t(160) * 128 * 3);
  // The same pixels as `closeup render` of the session.
  int w = 0, h = 0, ch = 0;
  const std::vector<float> frame = read_float_image(png.string(), w, h, ch);
  ASSERT_EQ(w, 160);
  ASSERT_EQ(h, 128);
  ASSERT_GE(ch, 3);
  size_t differ = 0, lit = 0;
  for (size_t i = 0; i < size_t(w) * h; ++i)
    for (int c = 0; c < 3; ++c) {
      const int a = int(std::lround(frame[i * ch + c] * 255.0f)), b = int(uint8_t(px[i * 3 + c]));
      differ += a != b;
      lit += b > 0;
    }
  EXPECT_EQ(differ, 0u);
  EXPECT_GT(lit, 1000u);  // not a blank image

  // pydicom (Debian's python3-pydicom) reads it too, to the same values.
  const fs::path out = tmp.path / "py.txt";
  const std::string script =
      "import pydicom,sys; d=pydicom.dcmread(sys.argv[1]); a=d.pixel_array; "
      "print(d.SOPClassUID); print(d.PatientName); print(d.PatientID); print(d.StudyInstanceUID); "
      "print(d.SeriesInstanceUID); print(d.Rows, d.Columns, d.SamplesPerPixel, d.PhotometricInterpretation); "
      "print(int(a.astype('int64').sum())); print(len(d.ImageComments))";
  ASSERT_EQ(std::system(("/usr/bin/python3 -c \"" + script + "\" '" + dcm.string() + "' > '" + out.string() + "'").c_str()),
            0);
  long long sum = 0;
  for (char c : px) sum += uint8_t(c);
  std::istringstream py(slurp(out));
  std::string line;
  std::vector<std::string> lines;
  while (std::getline(py, line)) lines.push_back(line);
  ASSERT_EQ(lines.size(), 8u) << slurp(out);
  EXPECT_EQ(lines[0], "1.2.840.10008.5.1.4.1.1.7");
  EXPECT_EQ(lines[1], "Doe^Jane");
  EXPECT_EQ(lines[2], "P-0042");
  EXPECT_EQ(lines[3], kStudyUid);
  EXPECT_EQ(lines[4], series);
  EXPECT_EQ(lines[5], "128 160 3 RGB");
  EXPECT_EQ(lines[6], std::to_string(sum));
  EXPECT_EQ(lines[7], std::to_string(slurp(session).size()));
}

namespace {

// Mean absolute difference per channel between RGB8 pixels and a frame read
// back as floats in [0, 1].
double mean_abs_diff(const std::vector<uint8_t>& rgb, const std::vector<float>& png, int channels) {
  double sum = 0;
  const size_t n = rgb.size() / 3;
  for (size_t i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) sum += std::fabs(double(rgb[3 * i + c]) - 255.0 * png[i * size_t(channels) + c]);
  return sum / double(3 * n);
}

// The GIF's frames as a player composites them: each must be whole (0, 0,
// the screen's size) and use the one global palette.
std::vector<std::vector<uint8_t>> gif_frames(const fs::path& gif, int& w, int& h) {
  int err = 0;
  GifFileType* g = DGifOpenFileName(gif.string().c_str(), &err);
  EXPECT_TRUE(g);
  if (!g) return {};
  EXPECT_EQ(DGifSlurp(g), GIF_OK);
  w = g->SWidth;
  h = g->SHeight;
  EXPECT_TRUE(g->SColorMap);
  EXPECT_EQ(g->SColorMap ? g->SColorMap->ColorCount : 0, 256);
  std::vector<std::vector<uint8_t>> out;
  for (int i = 0; i < g->ImageCount; ++i) {
    const SavedImage& im = g->SavedImages[i];
    EXPECT_EQ(im.ImageDesc.ColorMap, nullptr) << "frame " << i << " has a palette of its own";
    EXPECT_EQ(im.ImageDesc.Left, 0);
    EXPECT_EQ(im.ImageDesc.Top, 0);
    EXPECT_EQ(im.ImageDesc.Width, w) << "frame " << i << " is not whole";
    EXPECT_EQ(im.ImageDesc.Height, h);
    std::vector<uint8_t> rgb;
    for (int p = 0; p < im.ImageDesc.Width * im.ImageDesc.Height && g->SColorMap; ++p) {
      const GifColorType c = g->SColorMap->Colors[im.RasterBits[p]];
      rgb.insert(rgb.end(), {c.Red, c.Green, c.Blue});
    }
    out.push_back(rgb);
  }
  DGifCloseFile(g, &err);
  return out;
}

// The MP4's video stream: its packets (one per frame) and its frames decoded
// to RGB8, each with its frame index from its time stamp; `codec` gets its
// codec.
struct Mp4Content {
  AVCodecID codec = AV_CODEC_ID_NONE;
  int width = 0, height = 0, packets = 0;
  std::vector<std::pair<int, std::vector<uint8_t>>> frames;
};
Mp4Content read_mp4(const fs::path& mp4, int fps) {
  Mp4Content out;
  AVFormatContext* fmt = nullptr;
  if (avformat_open_input(&fmt, mp4.string().c_str(), nullptr, nullptr) < 0) return out;
  avformat_find_stream_info(fmt, nullptr);
  const int s = av_find_best_stream(fmt, AVMEDIA_TYPE_VIDEO, -1, -1, nullptr, 0);
  if (s >= 0) {
    const AVStream* st = fmt->streams[s];
    out.codec = st->codecpar->codec_id;
    out.width = st->codecpar->width;
    out.height = st->codecpar->height;
    const AVCodec* dec = avcodec_find_decoder(out.codec);
    AVCodecContext* ctx = avcodec_alloc_context3(dec);
    avcodec_parameters_to_context(ctx, st->codecpar);
    avcodec_open2(ctx, dec, nullptr);
    AVPacket* pkt = av_packet_alloc();
    AVFrame* f = av_frame_alloc();
    SwsContext* sws = nullptr;
    auto drain = [&] {
      while (avcodec_receive_frame(ctx, f) == 0) {
        sws = sws_getCachedContext(sws, f->width, f->height, AVPixelFormat(f->format), f->width, f->height,
                                   AV_PIX_FMT_RGB24, SWS_BICUBIC, nullptr, nullptr, nullptr);
        std::vector<uint8_t> rgb(size_t(f->width) * f->height * 3);
        uint8_t* dst[4] = {rgb.data(), nullptr, nullptr, nullptr};
        const int stride[4] = {3 * f->width, 0, 0, 0};
        sws_scale(sws, f->data, f->linesize, 0, f->height, dst, stride);
        const double t = double(f->best_effort_timestamp) * av_q2d(st->time_base);
        out.frames.push_back({int(std::lround(t * fps)), rgb});
      }
    };
    while (av_read_frame(fmt, pkt) >= 0) {
      if (pkt->stream_index == s) {
        ++out.packets;
        avcodec_send_packet(ctx, pkt);
      }
      av_packet_unref(pkt);
      drain();
    }
    avcodec_send_packet(ctx, nullptr);
    drain();
    sws_freeContext(sws);
    av_frame_free(&f);
    av_packet_free(&pkt);
    avcodec_free_context(&ctx);
  }
  avformat_close_input(&fmt);
  return out;
}

}  // namespace

TEST(Report, CineWritesAnAnimationThatTurns) {
  // Four frames over 90 degrees (0, 22.5, 45, 67.5: the square box's
  // silhouette changes) of the DICOM PET with one closeup, as a GIF and as
  // an MP4: every frame whole and equal to the rendered frame (the GIF
  // within its shared palette's quantisation, the MP4 within H.264's
  // compression), so nothing of the closeup's earlier positions stays.
  TempDir tmp;
  write_pet_series(tmp.path / "pet");
  const fs::path session = tmp.path / "c.session.json";
  {
    std::ofstream f(session);
    f << R"({"closeup_session": 1, "image": {"width": 96, "height": 96},
      "volumes": [{"name": "PET", "path": "pet", "modality": "PT"}], "overview": {"reference": "PET"},
      "closeups": [{"kind": "3d", "volumes": ["PET"], "style": "mip", "center_mm": [2, 2, 2], "size_mm": 40}]})";
  }
  const fs::path gif = tmp.path / "c.gif", mp4 = tmp.path / "c.mp4", pngs = tmp.path / "frames";
  ASSERT_EQ(cli({"closeup", "cine", session.string(), "--out", gif.string(), "--frames", "4", "--degrees", "90",
                 "--png-dir", pngs.string()}),
            0);
  ASSERT_EQ(cli({"closeup", "cine", session.string(), "--out", mp4.string(), "--frames", "4", "--degrees", "90"}), 0);
  std::vector<std::vector<float>> frames;
  int ch = 0;
  for (int i = 0; i < 4; ++i) {
    int w = 0, h = 0;
    char name[32];
    std::snprintf(name, sizeof name, "frame_%03d.png", i);
    frames.push_back(read_float_image((pngs / name).string(), w, h, ch));
    EXPECT_EQ(w, 96);
  }
  for (int i = 1; i < 4; ++i) EXPECT_NE(frames[i], frames[0]) << "frame " << i << " did not turn";
  int w = 0, h = 0;
  const auto from_gif = gif_frames(gif, w, h);
  ASSERT_EQ(from_gif.size(), 4u);
  EXPECT_EQ(w, 96);
  EXPECT_EQ(h, 96);
  for (int i = 0; i < 4; ++i) {
    EXPECT_LT(mean_abs_diff(from_gif[size_t(i)], frames[size_t(i)], ch), 2.0) << "GIF frame " << i;
    if (i > 0) {
      EXPECT_GT(mean_abs_diff(from_gif[size_t(i)], frames[0], ch), 2.0) << "GIF frame " << i << " is frame 0";
    }
  }
  // The MP4 holds the four frames, H.264 at 10 fps; each frame the decoder
  // returns is the rendered frame of its time stamp. (Debian's FFmpeg 5.1
  // decoder returns the last frame of such a short stream only sometimes:
  // all but the last must come back.)
  const Mp4Content m = read_mp4(mp4, 10);
  EXPECT_EQ(m.codec, AV_CODEC_ID_H264);
  EXPECT_EQ(m.packets, 4);
  EXPECT_EQ(m.width, 96);
  EXPECT_EQ(m.height, 96);
  EXPECT_GE(m.frames.size(), 3u);
  for (size_t i = 0; i < m.frames.size(); ++i) {
    EXPECT_EQ(m.frames[i].first, int(i)) << "MP4 frames out of order";
    ASSERT_LT(size_t(m.frames[i].first), frames.size());
    EXPECT_LT(mean_abs_diff(m.frames[i].second, frames[size_t(m.frames[i].first)], ch), 4.0) << "MP4 frame " << i;
  }
  // Bad input: one error.
  EXPECT_EQ(cli({"closeup", "cine", session.string(), "--out", gif.string(), "--frames", "1"}), 1);
  EXPECT_EQ(cli({"closeup", "cine", session.string(), "--out", (tmp.path / "c.avi").string()}), 1);
}

TEST(Report, WithoutIdentifiersNothingIsMadeUp) {
  TempDir tmp;
  ReportContent c;
  c.frame = {8, 4, std::vector<uint8_t>(8 * 4 * 4, 200)};
  c.mtv_threshold = "41%";
  CloseupRow row;
  row.kind = "2d";
  row.modalities = "CT";
  row.style = "slice";
  row.annotation = "no PET here";
  c.rows = {row};
  const fs::path pdf = tmp.path / "n.pdf", dcm = tmp.path / "n.dcm", txt = tmp.path / "n.txt";
  write_report_pdf(c, pdf.string());
  write_secondary_capture(c.frame, c.study, "{}", dcm.string());
  ASSERT_EQ(std::system(("pdftotext -layout '" + pdf.string() + "' '" + txt.string() + "'").c_str()), 0);
  const std::string text = slurp(txt);
  EXPECT_NE(text.find("Study identifiers: not known"), std::string::npos) << text;
  EXPECT_NE(text.find("no PET here"), std::string::npos) << text;
  EXPECT_EQ(text.find("Patient"), std::string::npos) << text;
  gdcm::ImageReader r;
  r.SetFileName(dcm.string().c_str());
  ASSERT_TRUE(r.Read());
  const gdcm::DataSet& ds = r.GetFile().GetDataSet();
  // Type-2 patient attributes are present and empty.
  for (uint16_t e : {uint16_t(0x0010), uint16_t(0x0020)}) {
    ASSERT_TRUE(ds.FindDataElement(gdcm::Tag(0x0010, e)));
    const gdcm::ByteValue* bv = ds.GetDataElement(gdcm::Tag(0x0010, e)).GetByteValue();
    EXPECT_TRUE(!bv || bv->GetLength() == 0);
  }
  // No temporary files are left next to the outputs.
  size_t files = 0;
  for (const auto& e : fs::directory_iterator(tmp.path)) files += e.is_regular_file();
  EXPECT_EQ(files, 3u);
  // A folder that does not exist: one error.
  EXPECT_THROW(write_report_pdf(c, (tmp.path / "missing" / "x.pdf").string()), Error);
}

}  // namespace
}  // namespace closeup
