// The Embree 3 ceiling for single-ray traversal on this machine: the same primitives and rays as
// glint (written by `cargo bench --bench embree_dump`), traced one ray at a time on one thread with
// rtcIntersect1 (primary rays, closest hit) and rtcOccluded1 (shadow rays). Built and run only by
// benches/embree.sh, never by the tests.
//
//   g++ -O3 -std=c++17 harness.cpp -lembree3 -o harness && ./harness scene.rays
#include <embree3/rtcore.h>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <vector>

static std::vector<char> data;
static size_t at = 0;
static uint32_t u32() { uint32_t v; std::memcpy(&v, &data[at], 4); at += 4; return v; }
static float f32() { float v; std::memcpy(&v, &data[at], 4); at += 4; return v; }

template <class F> static double median_mrays(size_t n, F f) {
  std::vector<double> t;
  for (int pass = 0; pass < 7; pass++) {
    auto a = std::chrono::steady_clock::now();
    volatile size_t count = f();
    (void)count;
    t.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - a).count());
  }
  std::sort(t.begin(), t.end());
  return n / t[3] / 1e6;
}

int main(int argc, char** argv) {
  if (argc < 2) { std::fprintf(stderr, "usage: harness scene.rays [device config, e.g. isa=sse2]\n"); return 2; }
  std::ifstream in(argv[1], std::ios::binary);
  data.assign(std::istreambuf_iterator<char>(in), {});
  if (data.size() < 8 || std::memcmp(data.data(), "GLNTRAYS", 8) != 0) { std::fprintf(stderr, "bad file\n"); return 1; }
  at = 8;
  // The device's configuration: none (Embree picks the widest ISA the CPU has: BVH8 with
  // AVX-512 on this project's Xeons), or e.g. "isa=sse2" for its 4-wide BVH4.
  RTCDevice device = rtcNewDevice(argc > 2 ? argv[2] : nullptr);
  RTCScene scene = rtcNewScene(device);
  uint32_t nt = u32();
  if (nt) {
    RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
    float* v = (float*)rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 12, 3 * nt);
    unsigned* idx = (unsigned*)rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 12, nt);
    for (uint32_t i = 0; i < 9 * nt; i++) v[i] = f32();
    for (uint32_t i = 0; i < 3 * nt; i++) idx[i] = i;
    rtcCommitGeometry(g);
    rtcAttachGeometry(scene, g);
    rtcReleaseGeometry(g);
  }
  uint32_t ns = u32();
  if (ns) {
    RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_SPHERE_POINT);
    float* v = (float*)rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT4, 16, ns);
    for (uint32_t i = 0; i < 4 * ns; i++) v[i] = f32();
    rtcCommitGeometry(g);
    rtcAttachGeometry(scene, g);
    rtcReleaseGeometry(g);
  }
  rtcCommitScene(scene);
  uint32_t np = u32();
  std::vector<float> prim(6 * (size_t)np);
  for (auto& x : prim) x = f32();
  uint32_t nsh = u32();
  std::vector<float> shad(7 * (size_t)nsh);
  for (auto& x : shad) x = f32();

  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  double p = median_mrays(np, [&] {
    size_t hits = 0;
    for (uint32_t i = 0; i < np; i++) {
      const float* r = &prim[6 * (size_t)i];
      RTCRayHit rh;
      rh.ray.org_x = r[0]; rh.ray.org_y = r[1]; rh.ray.org_z = r[2];
      rh.ray.dir_x = r[3]; rh.ray.dir_y = r[4]; rh.ray.dir_z = r[5];
      rh.ray.tnear = 0.0f; rh.ray.tfar = std::numeric_limits<float>::infinity();
      rh.ray.mask = 0xFFFFFFFF; rh.ray.flags = 0; rh.ray.time = 0.0f;
      rh.hit.geomID = RTC_INVALID_GEOMETRY_ID; rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
      rtcIntersect1(scene, &ctx, &rh);
      hits += rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
    }
    return hits;
  });
  double o = median_mrays(nsh, [&] {
    size_t blocked = 0;
    for (uint32_t i = 0; i < nsh; i++) {
      const float* r = &shad[7 * (size_t)i];
      RTCRay ray;
      ray.org_x = r[0]; ray.org_y = r[1]; ray.org_z = r[2];
      ray.dir_x = r[3]; ray.dir_y = r[4]; ray.dir_z = r[5];
      ray.tnear = 0.0f; ray.tfar = r[6];
      ray.mask = 0xFFFFFFFF; ray.flags = 0; ray.time = 0.0f;
      rtcOccluded1(scene, &ctx, &ray);
      blocked += ray.tfar < 0.0f;
    }
    return blocked;
  });
  std::printf("%.2f %.2f\n", p, o);
  rtcReleaseScene(scene);
  rtcReleaseDevice(device);
  return 0;
}
