// The spatial indexes a Domain keeps for the cell builder (internal).
#pragma once

#include "opd/box_index.h"
#include "opd/domain.h"

namespace opd {

template <int D>
struct DomainIndex {
  BoxIndex<D> pieces;          // the pieces' boxes, ids as in Domain::pieces()
  BoxIndex<D> boundary_faces;  // the boundary faces' boxes (empty for a convex domain)
};

}  // namespace opd
