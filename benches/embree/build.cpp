// Embree 3's BVH build of a triangle mesh, for the large-scene bench (benches/large.rs): reads
// the OBJ's `v` and `f` lines (triangles and polygons fanned, as glint does), builds one scene at
// the given quality on the given threads, and prints `parse_s build_s peak_bytes triangles`.
// Built and run only by the bench, never by the tests.
//
//   g++ -O3 -std=c++17 build.cpp -lembree3 -o build && ./build mesh.obj [low|medium|high] [threads] [device config]
#include <embree3/rtcore.h>
#include <sys/resource.h>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

static double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

int main(int argc, char** argv) {
  if (argc < 2) { std::fprintf(stderr, "usage: build mesh.obj [low|medium|high] [threads] [device config]\n"); return 2; }
  std::string q = argc > 2 ? argv[2] : "medium";
  int threads = argc > 3 ? std::atoi(argv[3]) : 0;
  double t0 = now();
  FILE* f = std::fopen(argv[1], "rb");
  if (!f) { std::perror(argv[1]); return 1; }
  std::vector<float> v;
  std::vector<unsigned> idx;
  char line[4096];
  while (std::fgets(line, sizeof line, f)) {
    if (line[0] == 'v' && line[1] == ' ') {
      char* p = line + 2;
      for (int k = 0; k < 3; k++) v.push_back(std::strtof(p, &p));
    } else if (line[0] == 'f' && line[1] == ' ') {
      char* p = line + 2;
      unsigned first = 0, prev = 0;
      for (int k = 0;; k++) {
        char* e;
        long i = std::strtol(p, &e, 10);
        if (e == p) break;
        p = e;
        while (*p && *p != ' ' && *p != '\t' && *p != '\n' && *p != '\r') p++;  // "/vt/vn"
        unsigned u = i > 0 ? unsigned(i - 1) : unsigned(v.size() / 3 + i);
        if (k == 0) first = u;
        else if (k >= 2) { idx.push_back(first); idx.push_back(prev); idx.push_back(u); }
        prev = u;
      }
    }
  }
  std::fclose(f);
  double t1 = now();
  std::string cfg = threads > 0 ? "threads=" + std::to_string(threads) : "";
  if (argc > 4) cfg += std::string(cfg.empty() ? "" : ",") + argv[4];
  RTCDevice device = rtcNewDevice(cfg.c_str());
  RTCScene scene = rtcNewScene(device);
  RTCBuildQuality quality = q == "low" ? RTC_BUILD_QUALITY_LOW : q == "high" ? RTC_BUILD_QUALITY_HIGH : RTC_BUILD_QUALITY_MEDIUM;
  rtcSetSceneBuildQuality(scene, quality);
  size_t nv = v.size() / 3, nt = idx.size() / 3;
  RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  rtcSetGeometryBuildQuality(g, quality);
  float* vb = (float*)rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 12, nv);
  unsigned* ib = (unsigned*)rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 12, nt);
  std::memcpy(vb, v.data(), v.size() * 4);
  std::memcpy(ib, idx.data(), idx.size() * 4);
  std::vector<float>().swap(v);
  std::vector<unsigned>().swap(idx);
  rtcCommitGeometry(g);
  rtcAttachGeometry(scene, g);
  rtcReleaseGeometry(g);
  double t2 = now();
  rtcCommitScene(scene);
  double t3 = now();
  struct rusage ru;
  getrusage(RUSAGE_SELF, &ru);
  std::printf("%.4f %.4f %ld %zu\n", t1 - t0, t3 - t2, ru.ru_maxrss * 1024L, nt);
  rtcReleaseScene(scene);
  rtcReleaseDevice(device);
  return 0;
}
