// shot_reference: command-line wrapper of pcl::SHOTEstimationOMP (SHOT352), the reference that
// nao_fusion.vision.shot.shot352 is checked against (tests/test_shot.py, benchmarks/bench_shot.py).
//
// usage: shot_reference IN.xyz OUT.csv SHOT_RADIUS [NORMAL_RADIUS]
//                       [--keypoints KP.xyz] [--lrf-radius R] [--threads T]
//   IN.xyz   whitespace lines "x y z" or "x y z nx ny nz" (normals used as given when present,
//            "nan" allowed; otherwise estimated by NormalEstimationOMP with NORMAL_RADIUS,
//            default SHOT_RADIUS/3).
//   KP.xyz   optional keypoint coordinates, lines "x y z"; the descriptors are computed at these
//            points with IN as the search surface (setSearchSurface). Without it: at every point.
//   --lrf-radius R   SHOTEstimation::setLRFRadius (default 0: PCL uses SHOT_RADIUS).
//   --threads T      SHOTEstimationOMP::setNumberOfThreads (default 0: all cores).
//   OUT.csv  one row per keypoint: 9 local-reference-frame values (x axis, y axis, z axis),
//            then 352 descriptor values; NaN where PCL aborts the description.
//   stderr   "compute_seconds=S" (wall time of SHOTEstimationOMP::compute, which includes the
//            KD-tree build and the LRF estimation; reading and writing files are excluded) and
//            "compute_cpu_seconds=C" (process CPU time of the same call, all threads).
#include <pcl/point_types.h>
#include <pcl/features/normal_3d_omp.h>
#include <pcl/features/shot_omp.h>
#include <pcl/search/kdtree.h>
#include <chrono>
#include <ctime>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <cstdlib>
#include <string>
#include <vector>

static int read_xyz(const char* path, pcl::PointCloud<pcl::PointXYZ>& cloud,
                    pcl::PointCloud<pcl::Normal>* normals, bool& have_n) {
  std::ifstream in(path);
  if (!in) { std::fprintf(stderr, "cannot open %s\n", path); return 1; }
  std::string line; have_n = true;
  while (std::getline(in, line)) {
    // strtof (not operator>>) so that "nan" parses: a NaN normal means "no normal" in PCL
    float v[6]; int k = 0; const char* c = line.c_str(); char* end = nullptr;
    while (k < 6) { float x = std::strtof(c, &end); if (end == c) break; v[k++] = x; c = end; }
    if (k < 3) continue;
    cloud.push_back(pcl::PointXYZ(v[0], v[1], v[2]));
    if (k == 6 && normals) normals->push_back(pcl::Normal(v[3], v[4], v[5])); else have_n = false;
  }
  return 0;
}

int main(int argc, char** argv) {
  std::vector<std::string> pos; std::string kp_path; float lrf_radius = 0; unsigned threads = 0;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--keypoints") && i + 1 < argc) kp_path = argv[++i];
    else if (!std::strcmp(argv[i], "--lrf-radius") && i + 1 < argc) lrf_radius = std::stof(argv[++i]);
    else if (!std::strcmp(argv[i], "--threads") && i + 1 < argc) threads = std::stoul(argv[++i]);
    else pos.push_back(argv[i]);
  }
  if (pos.size() < 3) {
    std::fprintf(stderr, "usage: %s IN.xyz OUT.csv SHOT_RADIUS [NORMAL_RADIUS] [--keypoints KP.xyz]"
                 " [--lrf-radius R] [--threads T]\n", argv[0]);
    return 2;
  }
  const float radius = std::stof(pos[2]);
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
  pcl::PointCloud<pcl::Normal>::Ptr normals(new pcl::PointCloud<pcl::Normal>);
  bool have_n = true;
  if (read_xyz(pos[0].c_str(), *cloud, normals.get(), have_n)) return 1;
  pcl::search::KdTree<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>);
  if (!have_n) {
    float nr = pos.size() > 3 ? std::stof(pos[3]) : radius / 3;
    pcl::NormalEstimationOMP<pcl::PointXYZ, pcl::Normal> ne;
    ne.setInputCloud(cloud); ne.setSearchMethod(tree); ne.setRadiusSearch(nr);
    normals->clear(); ne.compute(*normals);
  }
  pcl::SHOTEstimationOMP<pcl::PointXYZ, pcl::Normal, pcl::SHOT352> shot;
  shot.setNumberOfThreads(threads);
  if (!kp_path.empty()) {
    pcl::PointCloud<pcl::PointXYZ>::Ptr kp(new pcl::PointCloud<pcl::PointXYZ>); bool dummy;
    if (read_xyz(kp_path.c_str(), *kp, nullptr, dummy)) return 1;
    shot.setInputCloud(kp); shot.setSearchSurface(cloud);
  } else {
    shot.setInputCloud(cloud);
  }
  shot.setInputNormals(normals); shot.setSearchMethod(tree); shot.setRadiusSearch(radius);
  if (lrf_radius > 0) shot.setLRFRadius(lrf_radius);
  pcl::PointCloud<pcl::SHOT352> desc;
  auto t0 = std::chrono::steady_clock::now();
  std::clock_t c0 = std::clock();
  shot.compute(desc);
  double cpu = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
  double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  FILE* f = std::fopen(pos[1].c_str(), "w");
  if (!f) { std::fprintf(stderr, "cannot write %s\n", pos[1].c_str()); return 1; }
  for (const auto& d : desc) {
    for (int k = 0; k < 9; ++k) std::fprintf(f, "%.9g,", d.rf[k]);
    for (int k = 0; k < 352; ++k) std::fprintf(f, k < 351 ? "%.9g," : "%.9g\n", d.descriptor[k]);
  }
  std::fclose(f);
  std::fprintf(stderr, "wrote %zu descriptors (normals %s)\ncompute_seconds=%.6f\n"
               "compute_cpu_seconds=%.6f\n", desc.size(), have_n ? "given" : "estimated", secs, cpu);
  return 0;
}
