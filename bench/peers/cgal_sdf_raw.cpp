// Diagnostic companion of cgal_sdf.cpp: per face the centroid, CGAL's raw SDF (postprocess off) and the
// post-processed value; then the 49 segment counts. Build: g++ -O2 -DNDEBUG -std=c++17 cgal_sdf_raw.cpp
// -o cgal_sdf_raw -lgmp. Run: cgal_sdf_raw MESH OUT.txt [K LAMBDA LABELS.txt]. OUT.txt is read by
// `cargo xtask sdf-probe MESH OUT.txt` (faces matched by centroid).
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/mesh_segmentation.h>
#include <CGAL/Polygon_mesh_processing/IO/polygon_mesh_io.h>
#include <cstdio>
typedef CGAL::Exact_predicates_inexact_constructions_kernel K;
typedef CGAL::Surface_mesh<K::Point_3> Mesh;
typedef Mesh::Face_index Face;
int main(int argc, char** argv) {
  Mesh mesh;
  if (!CGAL::IO::read_polygon_mesh(argv[1], mesh)) return 1;
  auto raw = mesh.add_property_map<Face, double>("f:raw").first;
  auto post = mesh.add_property_map<Face, double>("f:post").first;
  CGAL::sdf_values(mesh, raw, 2.0 / 3.0 * CGAL_PI, 25, false);
  CGAL::sdf_values(mesh, post, 2.0 / 3.0 * CGAL_PI, 25, true);
  FILE* f = std::fopen(argv[2], "w");
  for (Face fd : faces(mesh)) {
    double c[3] = {0, 0, 0};
    for (auto v : vertices_around_face(halfedge(fd, mesh), mesh)) { auto p = mesh.point(v); c[0] += p.x() / 3; c[1] += p.y() / 3; c[2] += p.z() / 3; }
    std::fprintf(f, "%.17g %.17g %.17g %.17g %.17g\n", c[0], c[1], c[2], get(raw, fd), get(post, fd));
  }
  std::fclose(f);
  auto seg = mesh.add_property_map<Face, std::size_t>("f:seg").first;
  for (int k = 2; k <= 8; ++k) {
    std::printf("k=%d:", k);
    for (int l = 1; l <= 7; ++l) {
      std::size_t n = CGAL::segmentation_from_sdf_values(mesh, post, seg, k, l / 10.0);
      std::printf(" %zu", n);
    }
    std::printf("\n");
  }
  if (argc > 3) {  // labels for k, lambda
    int k = std::atoi(argv[3]); double l = std::atof(argv[4]);
    CGAL::segmentation_from_sdf_values(mesh, post, seg, k, l);
    FILE* g = std::fopen(argv[5], "w");
    for (Face fd : faces(mesh)) std::fprintf(g, "%zu\n", get(seg, fd));
    std::fclose(g);
  }
  return 0;
}
