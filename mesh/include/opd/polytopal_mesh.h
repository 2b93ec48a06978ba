// A conforming polygonal (2D) / polyhedral (3D) mesh built from a power
// diagram, in the form finite-element and virtual-element codes read: shared
// nodes, one cell per site, faces stored once with the two cells they
// separate, boundary faces tagged with the domain face they lie on.
//
// Construction (build_mesh) identifies vertices combinatorially. A cell
// vertex is named by what meets there: the sites whose cells meet (its own and
// the neighbours across its facets) and the domain feature it lies on — none,
// a plane of the domain (a piece's facet plane: boundary or interface between
// pieces), a line where two such planes meet (3D), or a domain vertex (the
// point where D or more of them meet; then the sites are not part of the name,
// every cell with a corner there shares that node). Two cell vertices with the
// same name are the same node; no distance between cell vertices is used. The
// domain's planes, lines and vertices are themselves recognized across the
// domain's convex pieces by their coefficients rounded to 1e-9 (normals) and
// 1e-9 of the domain's extent (offsets, points): that is the domain's input
// geometry, not the diagram's.
//
// Fallbacks, each counted in MeshBuildReport: a part vertex its facets do not
// pin down (more than D planes through one point leave copies joined by edges
// of no length) takes the name of its nearest neighbour along an edge of the
// part within 1e-11 of the extent (degenerate_vertices); any two nodes closer than 1e-11 of the extent
// are welded (welded_nodes); in 3D a node lying on another cell's face edge
// (within 1e-9 of the edge's length) is inserted into that edge
// (inserted_nodes). unmatched_names counts the names, off piece interfaces,
// that some site they name does not use. On generic input (random sites in a
// box) all are 0; tetrahedral domains have degenerate vertices wherever many
// tetrahedra meet.
//
// A site whose restricted cell has several convex parts (non-convex domains)
// becomes one cell: facets between its parts (kInteriorFace) are dropped and
// the parts' vertices on them are identified as above. A site whose cell is
// disconnected becomes one mesh cell per connected piece (reported). Since
// vertices are shared by name, a vertex of a neighbour on a cell's edge is a
// vertex of that cell too (no hanging nodes); such vertices (where a piece
// interface crosses a bisector) are kept, so edges of one cell may be
// collinear.
//
// Thread safety: build_mesh and check_mesh only read their arguments; a mesh
// is a plain value.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "opd/domain.h"
#include "opd/power_diagram.h"

namespace opd {

template <int D>
struct PolytopalMesh {
  std::vector<Vec<D>> node;  // distinct positions

  // Faces: 2D edges (two nodes), 3D polygons. Nodes of face f:
  // face_node[face_start[f] .. face_start[f + 1]). Orientation: 2D, cell
  // face_cell[f][0] lies on the left of node 0 -> node 1 (the cell's loop runs
  // that way); 3D, counter-clockwise seen from outside face_cell[f][0].
  // face_cell[f][1] is the cell on the other side (which sees the face
  // reversed), or -1 on the domain boundary.
  std::vector<int> face_start{0}, face_node;
  std::vector<std::array<int, 2>> face_cell;
  // Boundary faces: the domain face (BoundaryTag of the domain's boundary face
  // under the face's centroid; convex domains: id = the plane's index, box
  // sides 2 * axis + side after the half-spaces, group -1). Interior: {-1, -1}.
  std::vector<BoundaryTag> face_tag;
  std::vector<double> face_measure;  // length / area from the nodes

  // Cells. Faces of cell c: cell_face[cell_face_start[c] .. cell_face_start[c + 1]),
  // each f (the face as stored is outward) or ~f (= -f - 1: reversed). Nodes:
  // cell_node[cell_node_start[c] .. cell_node_start[c + 1]), in 2D the
  // counter-clockwise loop (cell_face lists the same edges in loop order), in
  // 3D the cell's distinct nodes, ascending.
  std::vector<int> cell_site;  // the site each cell comes from
  std::vector<int> cell_face_start{0}, cell_face;
  std::vector<int> cell_node_start{0}, cell_node;
  std::vector<double> cell_measure;   // area / volume from the nodes
  std::vector<Vec<D>> cell_centroid;  // from the nodes

  int node_count() const { return int(node.size()); }
  int face_count() const { return int(face_cell.size()); }
  int cell_count() const { return int(cell_site.size()); }
  bool is_boundary(int f) const { return face_cell[f][1] < 0; }
};

using PolytopalMesh2 = PolytopalMesh<2>;
using PolytopalMesh3 = PolytopalMesh<3>;

struct MeshBuildReport {
  int sites = 0, empty_sites = 0;
  int merged_sites = 0;         // sites of >= 2 convex parts written as one cell
  int disconnected_sites = 0;   // sites written as several cells (their pieces)
  std::vector<int> disconnected;  // those sites, ascending
  int cells_with_holes = 0;     // 2D: a cell whose boundary has an inner loop (written with its outer loop; faces include both)
  // Part vertices their facets do not pin down (where more than D planes meet,
  // clipping leaves copies joined by edges of no length; a facet of no area):
  // named as their nearest neighbour along an edge of the part (within 1e-11 of the extent).
  int degenerate_vertices = 0;
  int welded_nodes = 0;         // nodes merged by the distance fallback
  // 3D: vertices of one part of a cell on another part's facet edge (merged
  // convex pieces that do not meet facet to facet), found within 1e-9 of the
  // edge's length and joined to it so that the fragments merge.
  int interface_junctions = 0;
  int inserted_nodes = 0;       // 3D fallback: (node, face edge) pairs where a node within 1e-9 of an edge's length from it joined it
  int unmatched_names = 0;      // vertex names (off piece interfaces) some named cell does not use (before welding)
  int dropped_faces = 0;        // facets of zero length / fewer than 3 distinct nodes
  int degenerate_cells = 0;     // the diagram's CellView::degenerate cells (3D)
};

// Throws std::invalid_argument if the diagram was not computed on `domain`
// (a facet's plane is none of the domain's), std::runtime_error if a cell's
// boundary cannot be chained into loops (a bug).
template <int D>
PolytopalMesh<D> build_mesh(const PowerDiagram<D>& diagram, const Domain<D>& domain, MeshBuildReport* report = nullptr);

// Validity of a mesh against its domain; each field is measured on the mesh
// (nodes, faces, cells), not taken from the construction.
struct MeshChecks {
  int cells = 0, nodes = 0, faces = 0, boundary_faces = 0;
  int bad_interior_faces = 0;     // interior faces not used by exactly two cells with opposite orientations
  int bad_boundary_faces = 0;     // boundary faces not used by exactly one cell, as stored
  int open_cells = 0;             // 3D: cells whose faces do not close (a directed edge without its reverse)
  int hanging_nodes = 0;          // (edge, node) pairs: a node within 1e-9 of an edge's length from its interior
  int duplicated_nodes = 0;       // node pairs closer than 1e-12 of the domain's extent
  int euler_characteristic = 0;   // V - E + F (2D, F = cells), V - E + F - C (3D)
  double measure = 0, domain_measure = 0;                    // sum of cell measures; the domain's
  double boundary_measure = 0, domain_boundary_measure = 0;  // sum over boundary faces; the domain's
  double min_edge_ratio = 0;      // min over cells of (shortest edge) / (cell diameter)
  int min_edge_ratio_cell = -1;
  bool measures_match() const;    // both relative differences below 1e-9
  bool ok() const;                // no bad faces, open cells, hanging or duplicated nodes; measures match
};

template <int D>
MeshChecks check_mesh(const PolytopalMesh<D>& mesh, const Domain<D>& domain);

// The domain's boundary measure (perimeter / area): the sum of its boundary
// faces, or of the single piece's facets for a convex domain.
template <int D>
double domain_boundary_measure(const Domain<D>& domain);

// Per cell: its edges' lengths (3D: each face edge once) and the diameter (the
// largest node distance).
template <int D>
void cell_edges(const PolytopalMesh<D>& mesh, int cell, double& shortest, double& diameter);

}  // namespace opd
