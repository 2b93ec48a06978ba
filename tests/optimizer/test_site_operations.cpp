// The site moves of the paper's driver: the seeded generator, cell splits.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "opd/power_diagram.h"
#include "opd/site_operations.h"
#include "test_support.h"

using namespace opd;
using opd::test::random_sites;

TEST_CASE("different seeds give unrelated streams, not shifted copies") {
  // Regression: seeding splitmix64 with seed * step made seed s + 2k the
  // stream of seed s shifted by 2k draws, so a disk's rejection sampling gave
  // seeds 1 and 3 the same sites. Look for any shared draw among close seeds.
  std::vector<std::vector<std::uint64_t>> streams;
  for (std::uint64_t seed = 0; seed < 8; ++seed) {
    Random random(seed);
    std::vector<std::uint64_t> draws(1000);
    for (auto& d : draws) d = random.next();
    std::sort(draws.begin(), draws.end());
    streams.push_back(draws);
  }
  for (std::size_t a = 0; a < streams.size(); ++a)
    for (std::size_t b = a + 1; b < streams.size(); ++b) {
      std::vector<std::uint64_t> shared;
      std::set_intersection(streams[a].begin(), streams[a].end(), streams[b].begin(), streams[b].end(),
                            std::back_inserter(shared));
      CHECK_MESSAGE(shared.empty(), "seeds " << a << " and " << b << " share draws");
    }
  const Domain2 disk = disk_domain(Vec2(0, 0), 1);
  CHECK((random_sites<2>(disk, 50, 1) - random_sites<2>(disk, 50, 3)).cwiseAbs().maxCoeff() > 0.1);
}

TEST_CASE("a long thin cell is split across its short axis") {
  const Domain2 strip = Domain2::box(Vec2(0, 0), Vec2(4, 0.5));
  Points<2> one(2, 1);
  one << 1.0, 0.2;
  PowerDiagram2 d;
  d.compute(one, Eigen::VectorXd(), strip);
  const CellShape<2> shape = cell_shape<2>(d.cell(0));
  // The cell is the strip: centroid (2, 0.25), short axis y, short side 0.5
  // (variance 0.5^2 / 12 along y).
  CHECK(shape.centroid.x() == doctest::Approx(2.0));
  CHECK(std::abs(shape.short_axis.y()) == doctest::Approx(1.0));
  CHECK(shape.short_length == doctest::Approx(0.5));
  // The paper's insertion: the new site next to the old one along the short axis
  // (y); the other reading splits along the long axis (x).
  Vec2 a, b;
  split_cell<2>(shape, SplitAxis::short_axis, a, b);
  CHECK(a.x() == doctest::Approx(2.0));
  CHECK(b.x() == doctest::Approx(2.0));
  CHECK(std::abs(a.y() - b.y()) == doctest::Approx(0.25));
  split_cell<2>(shape, SplitAxis::long_axis, a, b);
  CHECK(a.y() == doctest::Approx(0.25));
  CHECK(b.y() == doctest::Approx(0.25));
  CHECK(std::abs(a.x() - b.x()) == doctest::Approx(0.25));
  CHECK(std::abs(shape.long_axis.x()) == doctest::Approx(1.0));
  CHECK(shape.long_length == doctest::Approx(4.0));
  // In f's metric, S = |H|^(1/2) with 1% of the top eigenvalue added: under
  // H = diag(1, 900) the 4 x 0.5 strip measures 4 sqrt(10) = 12.6 by
  // 0.5 sqrt(909) = 15.1, longest along y; under diag(1, 49) 4.9 by 3.5, and
  // under diag(4, 1) or H = 0, along x. Negative eigenvalues count by their size.
  const auto metric = [&](double hxx, double hyy, double hxy = 0) {
    Eigen::Matrix2d H;
    H << hxx, hxy, hxy, hyy;
    return metric_long_axis<2>(shape, H);
  };
  CHECK(std::abs(metric(1, 900).y()) == doctest::Approx(1.0));
  CHECK(std::abs(metric(-1, -900).y()) == doctest::Approx(1.0));
  CHECK(std::abs(metric(4, 1).x()) == doctest::Approx(1.0));
  CHECK(std::abs(metric(0, 0).x()) == doctest::Approx(1.0));
  CHECK(std::abs(metric(1, 49).x()) == doctest::Approx(1.0));
  CHECK(std::abs(metric(NAN, 1).x()) == doctest::Approx(1.0));
  // A rotated metric: H with eigenvector (1, 1) / sqrt(2) of eigenvalue 200
  // and (1, -1) / sqrt(2) of 0 makes the strip's x extent 10x longer along
  // (1, 1) in metric units; the axis comes back in the domain's coordinates.
  const Vec2 diagonal = metric(100, 100, 100);
  CHECK(diagonal.norm() == doctest::Approx(1.0));
  CHECK(diagonal.x() * diagonal.y() > 0);
  CellShape<2> split_shape = shape;
  split_shape.metric_axis = metric(1, 900);
  split_cell<2>(split_shape, SplitAxis::metric_axis, a, b);
  CHECK(std::abs(a.y() - b.y()) == doctest::Approx(0.25));  // a quarter of the short side each way
  CHECK(a.x() == doctest::Approx(2.0));
  split_shape.metric_axis.setZero();  // not set: the long axis
  split_cell<2>(split_shape, SplitAxis::metric_axis, a, b);
  CHECK(std::abs(a.x() - b.x()) == doctest::Approx(0.25));
  // 3D: a slab thin along z.
  const Domain3 slab = Domain3::box(Vec3(0, 0, 0), Vec3(2, 3, 0.3));
  Points<3> one3(3, 1);
  one3 << 1, 1, 0.1;
  PowerDiagram3 d3;
  d3.compute(one3, Eigen::VectorXd(), slab);
  const CellShape<3> s3 = cell_shape<3>(d3.cell(0));
  CHECK(std::abs(s3.short_axis.z()) == doctest::Approx(1.0));
  CHECK(s3.short_length == doctest::Approx(0.3));
}

TEST_CASE("a weighted split keeps half of the host's cell and gives the new site the rest, in any gauge") {
  // Four 1 x 0.5 cells of [0, 2] x [0, 1] (sites at the cell centres, no weights),
  // and the same diagram in a squashed, shifted gauge like the OVT one: x -> s x + t,
  // w -> (s^2 - s) |x|^2 + 2 t.(s x) change every power distance into s times it
  // plus one function of y, so the cells are the same, with the sites far outside
  // them (bench_soak seed 250). A fifth site, hidden, is to be revived.
  const Domain2 box = Domain2::box(Vec2(0, 0), Vec2(2, 1));
  Points<2> plain(2, 5);
  plain << 0.5, 1.5, 0.5, 1.5, -50, 0.25, 0.25, 0.75, 0.75, 50;
  Eigen::VectorXd plain_w = Eigen::VectorXd::Zero(5);
  plain_w[4] = -1e6;
  const double s = 0.05;
  const Vec2 t(3, -2);
  Points<2> squashed(2, 5);
  Eigen::VectorXd squashed_w(5);
  for (int i = 0; i < 5; ++i) {
    squashed.col(i) = s * plain.col(i) + t;
    squashed_w[i] = s * plain_w[i] + (s * s - s) * plain.col(i).squaredNorm() + 2 * t.dot(s * plain.col(i));
  }
  std::vector<double> measures[2];
  int gauge = 0;
  for (auto* sw : {&plain, &squashed}) {
    Points<2>& sites = *sw;
    Eigen::VectorXd& weights = gauge == 0 ? plain_w : squashed_w;
    PowerDiagram2 d;
    d.compute(sites, weights, box);
    for (int i = 0; i < 4; ++i) CHECK(d.cell(i).measure == doctest::Approx(0.5));
    REQUIRE(d.cell(4).empty);
    // Revive site 4 in cell 0 ([0, 1] x [0, 0.5], short axis y): the host keeps
    // exactly [0, 1] x [0, 0.25] (it loses only to the new site, across y = 0.25),
    // the new cell holds [0, 1] x [0.25, 0.5] and a little of the neighbours.
    Vec2 site;
    split_weighted<2>(d, sites, weights, 0, SplitAxis::short_axis, site, weights[4]);
    sites.col(4) = site;
    d.compute(sites, weights, box);
    REQUIRE_FALSE(d.cell(4).empty);
    CHECK(d.cell(0).measure == doctest::Approx(0.25).epsilon(1e-12));
    CHECK(d.cell(0).centroid.y() == doctest::Approx(0.125).epsilon(1e-12));
    CHECK(d.cell(4).measure > 0.25);
    CHECK(d.cell(4).measure < 0.4);
    CHECK(d.total_measure() == doctest::Approx(2).epsilon(1e-14));
    for (int i = 0; i < 5; ++i) measures[gauge].push_back(d.cell(i).measure);
    ++gauge;
  }
  // The same cells in both gauges: the split follows the gauge.
  for (int i = 0; i < 5; ++i) CHECK(measures[1][i] == doctest::Approx(measures[0][i]).epsilon(1e-9));
}
