#include "embree_renderer.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <embree3/rtcore.h>

namespace clothmpc::rgbd_sim {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kNaNf = std::numeric_limits<float>::quiet_NaN();

// The 12 triangles of a box whose corner (i, j, k) is vertex i + 2j + 4k.
constexpr unsigned kBoxTriangles[12][3] = {
    {0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6},   // k = 0, k = 1
    {0, 1, 4}, {1, 5, 4}, {2, 6, 3}, {3, 6, 7},   // j = 0, j = 1
    {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};  // i = 0, i = 1

// Tile shape (width x height) of a packet: coherent rays share a BVH traversal.
void TileShape(int packet, int& w, int& h) {
  switch (packet) {
    case 4: w = 2; h = 2; break;
    case 8: w = 4; h = 2; break;
    case 16: w = 4; h = 4; break;
    default: w = 1; h = 1; break;
  }
}

template <class RayHitN, int N>
void IntersectPacket(const int* valid, RTCScene scene, RTCIntersectContext* ctx, RayHitN* rh);

template <>
void IntersectPacket<RTCRayHit4, 4>(const int* valid, RTCScene s, RTCIntersectContext* c,
                                    RTCRayHit4* rh) {
  rtcIntersect4(valid, s, c, rh);
}
template <>
void IntersectPacket<RTCRayHit8, 8>(const int* valid, RTCScene s, RTCIntersectContext* c,
                                    RTCRayHit8* rh) {
  rtcIntersect8(valid, s, c, rh);
}
template <>
void IntersectPacket<RTCRayHit16, 16>(const int* valid, RTCScene s, RTCIntersectContext* c,
                                      RTCRayHit16* rh) {
  rtcIntersect16(valid, s, c, rh);
}

}  // namespace

struct EmbreeRenderer::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  RTCGeometry cloth = nullptr;
  unsigned cloth_id = 0;
  std::vector<RTCGeometry> boxes;
  std::vector<unsigned> box_ids;
  std::vector<bool> box_enabled;
  mesh::Grid grid;
  int prev_u0 = 0, prev_v0 = 0, prev_u1 = 0, prev_v1 = 0;

  void Store(DepthImage& img, int u, int v, unsigned geom, float tfar) const {
    const int i = img.index(u, v);
    if (geom == RTC_INVALID_GEOMETRY_ID) return;  // already cleared
    img.label[i] = geom == cloth_id ? kCloth : kOccluder;
    img.depth_m[i] = tfar;  // the ray direction has z = 1, so tfar is the depth z
  }

  template <class RayHitN, int N>
  void CastPackets(const Intrinsics& cam, DepthImage& img, int tw, int th) {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    alignas(64) RayHitN rh;
    alignas(64) int valid[N];
    int lane_u[N], lane_v[N];
    for (int v0 = img.v0; v0 < img.v1; v0 += th) {
      for (int u0 = img.u0; u0 < img.u1; u0 += tw) {
        for (int l = 0; l < N; ++l) {
          const int u = u0 + l % tw, v = v0 + l / tw;
          lane_u[l] = u;
          lane_v[l] = v;
          valid[l] = (u < img.u1 && v < img.v1) ? -1 : 0;
          rh.ray.org_x[l] = rh.ray.org_y[l] = rh.ray.org_z[l] = 0.0f;
          rh.ray.dir_x[l] = static_cast<float>((u - cam.cx_px) / cam.fx_px);
          rh.ray.dir_y[l] = static_cast<float>((v - cam.cy_px) / cam.fy_px);
          rh.ray.dir_z[l] = 1.0f;
          rh.ray.tnear[l] = 0.0f;
          rh.ray.tfar[l] = kInf;
          rh.ray.time[l] = 0.0f;
          rh.ray.mask[l] = 0xFFFFFFFFu;
          rh.ray.id[l] = l;
          rh.ray.flags[l] = 0;
          rh.hit.geomID[l] = RTC_INVALID_GEOMETRY_ID;
          rh.hit.instID[0][l] = RTC_INVALID_GEOMETRY_ID;
        }
        IntersectPacket<RayHitN, N>(valid, scene, &ctx, &rh);
        for (int l = 0; l < N; ++l) {
          if (valid[l]) Store(img, lane_u[l], lane_v[l], rh.hit.geomID[l], rh.ray.tfar[l]);
        }
        img.rays_cast += N;
      }
    }
  }

  void CastSingle(const Intrinsics& cam, DepthImage& img) {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    RTCRayHit rh;
    for (int v = img.v0; v < img.v1; ++v) {
      for (int u = img.u0; u < img.u1; ++u) {
        rh.ray.org_x = rh.ray.org_y = rh.ray.org_z = 0.0f;
        rh.ray.dir_x = static_cast<float>((u - cam.cx_px) / cam.fx_px);
        rh.ray.dir_y = static_cast<float>((v - cam.cy_px) / cam.fy_px);
        rh.ray.dir_z = 1.0f;
        rh.ray.tnear = 0.0f;
        rh.ray.tfar = kInf;
        rh.ray.time = 0.0f;
        rh.ray.mask = 0xFFFFFFFFu;
        rh.ray.id = 0;
        rh.ray.flags = 0;
        rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
        rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
        rtcIntersect1(scene, &ctx, &rh);
        Store(img, u, v, rh.hit.geomID, rh.ray.tfar);
        ++img.rays_cast;
      }
    }
  }
};

EmbreeRenderer::EmbreeRenderer(const mesh::Grid& cloth, int num_occluders, int packet)
    : impl_(std::make_unique<Impl>()), packet_(packet) {
  if (packet != 1 && packet != 4 && packet != 8 && packet != 16) {
    throw std::runtime_error("EmbreeRenderer: packet " + std::to_string(packet) +
                             "; expected 1, 4, 8 or 16");
  }
  mesh::CheckGrid(cloth);
  Impl& m = *impl_;
  m.grid = cloth;
  // One build thread: the machine is shared and the scene is tiny (a refit of ~300 triangles).
  m.device = rtcNewDevice("threads=1,set_affinity=0");
  if (m.device == nullptr) {
    throw std::runtime_error("Embree: rtcNewDevice failed (error " +
                             std::to_string(rtcGetDeviceError(nullptr)) + ")");
  }
  m.scene = rtcNewScene(m.device);
  rtcSetSceneFlags(m.scene, RTC_SCENE_FLAG_DYNAMIC);
  rtcSetSceneBuildQuality(m.scene, RTC_BUILD_QUALITY_LOW);

  m.cloth = rtcNewGeometry(m.device, RTC_GEOMETRY_TYPE_TRIANGLE);
  float* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(
      m.cloth, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float),
      cloth.num_nodes()));
  std::fill(vertices, vertices + 3 * cloth.num_nodes(), 0.0f);
  const int quads = (cloth.n_rows - 1) * (cloth.n_cols - 1);
  unsigned* idx = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
      m.cloth, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), 2 * quads));
  int t = 0;
  for (int r = 0; r + 1 < cloth.n_rows; ++r) {
    for (int c = 0; c + 1 < cloth.n_cols; ++c) {
      const unsigned a = cloth.node(r, c), b = cloth.node(r, c + 1), d = cloth.node(r + 1, c),
                     e = cloth.node(r + 1, c + 1);
      const unsigned tri[2][3] = {{a, b, e}, {a, e, d}};
      for (const auto& tr : tri) {
        idx[3 * t] = tr[0];
        idx[3 * t + 1] = tr[1];
        idx[3 * t + 2] = tr[2];
        ++t;
      }
    }
  }
  // The topology is fixed: later commits only refit the BVH to the moved vertices.
  rtcSetGeometryBuildQuality(m.cloth, RTC_BUILD_QUALITY_REFIT);
  rtcCommitGeometry(m.cloth);
  m.cloth_id = rtcAttachGeometry(m.scene, m.cloth);

  for (int i = 0; i < num_occluders; ++i) {
    RTCGeometry g = rtcNewGeometry(m.device, RTC_GEOMETRY_TYPE_TRIANGLE);
    float* bv = static_cast<float*>(rtcSetNewGeometryBuffer(
        g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), 8));
    std::fill(bv, bv + 24, 0.0f);
    unsigned* bi = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
        g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), 12));
    for (int k = 0; k < 12; ++k) {
      for (int j = 0; j < 3; ++j) bi[3 * k + j] = kBoxTriangles[k][j];
    }
    rtcSetGeometryBuildQuality(g, RTC_BUILD_QUALITY_REFIT);
    rtcCommitGeometry(g);
    m.box_ids.push_back(rtcAttachGeometry(m.scene, g));
    rtcDisableGeometry(g);
    m.boxes.push_back(g);
    m.box_enabled.push_back(false);
  }
  rtcCommitScene(m.scene);
}

EmbreeRenderer::~EmbreeRenderer() {
  Impl& m = *impl_;
  for (RTCGeometry g : m.boxes) rtcReleaseGeometry(g);
  if (m.cloth) rtcReleaseGeometry(m.cloth);
  if (m.scene) rtcReleaseScene(m.scene);
  if (m.device) rtcReleaseDevice(m.device);
}

void EmbreeRenderer::Render(const Eigen::Matrix3Xd& cloth_C,
                            const std::vector<BoxCorners>& occluders_C,
                            const std::vector<bool>& active, const Intrinsics& cam,
                            int margin_px, DepthImage& img) {
  Impl& m = *impl_;
  if (cloth_C.cols() != m.grid.num_nodes() || occluders_C.size() != m.boxes.size() ||
      active.size() != m.boxes.size()) {
    throw std::runtime_error("EmbreeRenderer::Render: sizes differ from the construction");
  }
  if (img.width != cam.width_px || img.height != cam.height_px) {
    img.width = cam.width_px;
    img.height = cam.height_px;
    img.depth_m.assign(static_cast<size_t>(img.width) * img.height, kNaNf);
    img.label.assign(static_cast<size_t>(img.width) * img.height, kNothing);
    m.prev_u0 = m.prev_v0 = 0;
    m.prev_u1 = img.width;
    m.prev_v1 = img.height;
  }
  // Clear what the previous frame wrote.
  for (int v = m.prev_v0; v < m.prev_v1; ++v) {
    std::fill(img.depth_m.begin() + img.index(m.prev_u0, v),
              img.depth_m.begin() + img.index(m.prev_u1, v), kNaNf);
    std::fill(img.label.begin() + img.index(m.prev_u0, v),
              img.label.begin() + img.index(m.prev_u1, v), kNothing);
  }

  // Update the vertex buffers and recommit (refit), never rebuild the device.
  float* vertices =
      static_cast<float*>(rtcGetGeometryBufferData(m.cloth, RTC_BUFFER_TYPE_VERTEX, 0));
  double u_min = HUGE_VAL, u_max = -HUGE_VAL, v_min = HUGE_VAL, v_max = -HUGE_VAL;
  bool behind = false;
  for (Eigen::Index k = 0; k < cloth_C.cols(); ++k) {
    const Eigen::Vector3d p = cloth_C.col(k);
    for (int a = 0; a < 3; ++a) vertices[3 * k + a] = static_cast<float>(p[a]);
    if (!(p.z() > 1e-3)) {
      behind = true;
      continue;
    }
    const Eigen::Vector2d uv = cam.Project(p);
    u_min = std::min(u_min, uv.x());
    u_max = std::max(u_max, uv.x());
    v_min = std::min(v_min, uv.y());
    v_max = std::max(v_max, uv.y());
  }
  rtcUpdateGeometryBuffer(m.cloth, RTC_BUFFER_TYPE_VERTEX, 0);
  rtcCommitGeometry(m.cloth);
  for (size_t i = 0; i < m.boxes.size(); ++i) {
    if (active[i]) {
      float* bv =
          static_cast<float*>(rtcGetGeometryBufferData(m.boxes[i], RTC_BUFFER_TYPE_VERTEX, 0));
      for (int k = 0; k < 8; ++k) {
        for (int a = 0; a < 3; ++a) bv[3 * k + a] = static_cast<float>(occluders_C[i][k][a]);
      }
      rtcUpdateGeometryBuffer(m.boxes[i], RTC_BUFFER_TYPE_VERTEX, 0);
      rtcCommitGeometry(m.boxes[i]);
      if (!m.box_enabled[i]) rtcEnableGeometry(m.boxes[i]);
    } else if (m.box_enabled[i]) {
      rtcDisableGeometry(m.boxes[i]);
    }
    m.box_enabled[i] = active[i];
  }
  rtcCommitScene(m.scene);

  if (behind) {
    img.u0 = img.v0 = 0;
    img.u1 = img.width;
    img.v1 = img.height;
  } else {
    img.u0 = std::clamp(static_cast<int>(std::floor(u_min)) - margin_px, 0, img.width);
    img.u1 = std::clamp(static_cast<int>(std::ceil(u_max)) + margin_px + 1, 0, img.width);
    img.v0 = std::clamp(static_cast<int>(std::floor(v_min)) - margin_px, 0, img.height);
    img.v1 = std::clamp(static_cast<int>(std::ceil(v_max)) + margin_px + 1, 0, img.height);
  }
  m.prev_u0 = img.u0;
  m.prev_u1 = img.u1;
  m.prev_v0 = img.v0;
  m.prev_v1 = img.v1;
  img.rays_cast = 0;
  if (img.u0 >= img.u1 || img.v0 >= img.v1) return;
  int tw = 1, th = 1;
  TileShape(packet_, tw, th);
  switch (packet_) {
    case 4: m.CastPackets<RTCRayHit4, 4>(cam, img, tw, th); break;
    case 8: m.CastPackets<RTCRayHit8, 8>(cam, img, tw, th); break;
    case 16: m.CastPackets<RTCRayHit16, 16>(cam, img, tw, th); break;
    default: m.CastSingle(cam, img); break;
  }
}

}  // namespace clothmpc::rgbd_sim
