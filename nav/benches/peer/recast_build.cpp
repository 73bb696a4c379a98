// The navmesh build's native peer: Recast/Detour in C++ (Debian's
// librecast-dev, Recast 1.5.1), the same solo-mesh pipeline and settings
// as recast_build.mjs (npm recast-navigation's generateSoloNavMesh), on the
// triangles of an OBJ written from a homeseek GLB.
// Build: g++ -O2 -o recast_build recast_build.cpp -I/usr/include/recastnavigation -lRecast -lDetour
// Usage: ./recast_build FILE.obj   (BENCHMARKS.md, navigation)
#include <Recast.h>
#include <DetourNavMesh.h>
#include <DetourNavMeshBuilder.h>
#include <DetourAlloc.h>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

static bool read_obj(const char* path, std::vector<float>& v, std::vector<int>& t) {
  std::ifstream in(path);
  if (!in) return false;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream s(line);
    std::string tag;
    s >> tag;
    if (tag == "v") {
      float x, y, z;
      s >> x >> y >> z;
      v.insert(v.end(), {x, y, z});
    } else if (tag == "f") {
      std::vector<int> f;
      std::string c;
      while (s >> c) f.push_back(std::atoi(c.c_str()) - 1);  // "i", "i/j", "i//k"
      for (size_t k = 1; k + 1 < f.size(); k++) t.insert(t.end(), {f[0], f[k], f[k + 1]});
    }
  }
  return true;
}

// One build; returns false and says why on failure.
static bool build(const std::vector<float>& v, const std::vector<int>& t, int& polys) {
  rcContext ctx(false);
  const int nv = (int)v.size() / 3, nt = (int)t.size() / 3;
  rcConfig cfg;
  std::memset(&cfg, 0, sizeof(cfg));
  const float ch = 0.2f, cs = 0.05f;
  cfg.cs = cs;
  cfg.ch = ch;
  cfg.walkableSlopeAngle = 45;
  cfg.walkableHeight = (int)std::ceil(1.5f / ch);
  cfg.walkableClimb = (int)std::floor(0.2f / ch);
  cfg.walkableRadius = (int)std::ceil(0.1f / cs);
  cfg.maxEdgeLen = (int)std::round(12 / cs);
  cfg.maxSimplificationError = 1.3f;
  cfg.minRegionArea = 20;
  cfg.mergeRegionArea = 20;
  cfg.maxVertsPerPoly = 6;
  cfg.detailSampleDist = 6;
  cfg.detailSampleMaxError = 1;
  rcCalcBounds(v.data(), nv, cfg.bmin, cfg.bmax);
  rcCalcGridSize(cfg.bmin, cfg.bmax, cfg.cs, &cfg.width, &cfg.height);
  rcHeightfield* hf = rcAllocHeightfield();
  if (!rcCreateHeightfield(&ctx, *hf, cfg.width, cfg.height, cfg.bmin, cfg.bmax, cfg.cs, cfg.ch)) return false;
  std::vector<unsigned char> areas(nt, 0);
  rcMarkWalkableTriangles(&ctx, cfg.walkableSlopeAngle, v.data(), nv, t.data(), nt, areas.data());
  if (!rcRasterizeTriangles(&ctx, v.data(), nv, t.data(), areas.data(), nt, *hf, cfg.walkableClimb)) return false;
  rcFilterLowHangingWalkableObstacles(&ctx, cfg.walkableClimb, *hf);
  rcFilterLedgeSpans(&ctx, cfg.walkableHeight, cfg.walkableClimb, *hf);
  rcFilterWalkableLowHeightSpans(&ctx, cfg.walkableHeight, *hf);
  rcCompactHeightfield* chf = rcAllocCompactHeightfield();
  if (!rcBuildCompactHeightfield(&ctx, cfg.walkableHeight, cfg.walkableClimb, *hf, *chf)) return false;
  rcFreeHeightField(hf);
  if (!rcErodeWalkableArea(&ctx, cfg.walkableRadius, *chf)) return false;
  if (!rcBuildDistanceField(&ctx, *chf)) return false;
  if (!rcBuildRegions(&ctx, *chf, 0, cfg.minRegionArea, cfg.mergeRegionArea)) return false;
  rcContourSet* cset = rcAllocContourSet();
  if (!rcBuildContours(&ctx, *chf, cfg.maxSimplificationError, cfg.maxEdgeLen, *cset)) return false;
  rcPolyMesh* pm = rcAllocPolyMesh();
  if (!rcBuildPolyMesh(&ctx, *cset, cfg.maxVertsPerPoly, *pm)) return false;
  rcPolyMeshDetail* dm = rcAllocPolyMeshDetail();
  if (!rcBuildPolyMeshDetail(&ctx, *pm, *chf, cfg.detailSampleDist, cfg.detailSampleMaxError, *dm)) return false;
  rcFreeCompactHeightfield(chf);
  rcFreeContourSet(cset);
  for (int i = 0; i < pm->npolys; i++) pm->flags[i] = 1;
  dtNavMeshCreateParams p;
  std::memset(&p, 0, sizeof(p));
  p.verts = pm->verts;
  p.vertCount = pm->nverts;
  p.polys = pm->polys;
  p.polyAreas = pm->areas;
  p.polyFlags = pm->flags;
  p.polyCount = pm->npolys;
  p.nvp = pm->nvp;
  p.detailMeshes = dm->meshes;
  p.detailVerts = dm->verts;
  p.detailVertsCount = dm->nverts;
  p.detailTris = dm->tris;
  p.detailTriCount = dm->ntris;
  p.walkableHeight = 1.5f;
  p.walkableRadius = 0.1f;
  p.walkableClimb = 0.2f;
  rcVcopy(p.bmin, pm->bmin);
  rcVcopy(p.bmax, pm->bmax);
  p.cs = cfg.cs;
  p.ch = cfg.ch;
  p.buildBvTree = true;
  unsigned char* data = nullptr;
  int size = 0;
  if (!dtCreateNavMeshData(&p, &data, &size)) return false;
  dtNavMesh* nav = dtAllocNavMesh();
  if (dtStatusFailed(nav->init(data, size, DT_TILE_FREE_DATA))) return false;
  polys = pm->npolys;
  dtFreeNavMesh(nav);
  rcFreePolyMesh(pm);
  rcFreePolyMeshDetail(dm);
  return true;
}

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s FILE.obj\n", argv[0]);
    return 2;
  }
  std::vector<float> v;
  std::vector<int> t;
  if (!read_obj(argv[1], v, t)) {
    std::fprintf(stderr, "cannot read %s\n", argv[1]);
    return 1;
  }
  std::printf("%zu triangles, %zu vertices\n", t.size() / 3, v.size() / 3);
  for (int k = 0; k < 5; k++) {
    auto t0 = std::chrono::steady_clock::now();
    int polys = 0;
    if (!build(v, t, polys)) {
      std::fprintf(stderr, "build %d failed\n", k);
      return 1;
    }
    double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    std::printf("build %d: %.1f ms (%d polygons)\n", k, ms, polys);
  }
  return 0;
}
