"""Occupancy maps: scale and origin, the distance field against analytic distances, built-in maps."""

import numpy as np
import pytest
from PIL import Image

from amsv_blocks.avoidance.maps import BUILTIN_MAPS, OccupancyMap, load_map


def _square_map(res=2.0, origin=(100.0, -50.0)):
    # 50 x 40 image, a 10 x 10 block of land at rows 10..19, cols 20..29 (image order)
    img = np.ones((40, 50), dtype=bool)
    img[10:20, 20:30] = False
    return OccupancyMap(img, res, origin), img


def test_scale_and_origin_place_the_land_where_the_image_says():
    occ, _ = _square_map()
    x0, x1, y0, y1 = occ.extent
    assert (x0, x1, y0, y1) == (100.0, 200.0, -50.0, 30.0)
    # land block: cols 20..29 -> x in [140, 160]; rows 10..19 from the top -> y in [-50+2*20, -50+2*30] = [-10, 10]
    assert occ.clearance(np.array([150.0]), np.array([0.0]))[0] < 0
    assert occ.clearance(np.array([150.0]), np.array([20.0]))[0] > 0


def test_distance_field_matches_analytic_distance_to_the_block():
    occ, _ = _square_map()
    # points east of the block (x > 160) at y = 0: distance x - 160
    x = np.array([165.0, 170.0, 175.0])
    np.testing.assert_allclose(occ.clearance(x, np.zeros(3)), x - 160.0, atol=occ.resolution / 2 + 1e-9)
    # a corner: the Euclidean distance, not the chessboard one
    d = occ.clearance(np.array([168.0]), np.array([16.0]))[0]
    assert d == pytest.approx(10.0, abs=occ.resolution)


def test_outside_the_map_is_land():
    occ, _ = _square_map()
    assert occ.clearance(np.array([50.0, 250.0]), np.array([0.0, 0.0])).max() < -40.0


def test_png_round_trip(tmp_path):
    _, img = _square_map()
    path = tmp_path / "m.png"
    Image.fromarray(np.where(img, 255, 0).astype(np.uint8)).save(path)
    occ = OccupancyMap.from_image(path, 2.0, (100.0, -50.0))
    np.testing.assert_array_equal(occ.image(), img)


def test_connected_detects_an_enclosed_start():
    img = np.ones((60, 60), dtype=bool)
    img[20:40, 20] = img[20:40, 39] = img[20, 20:40] = img[39, 20:40] = False  # a ring of land
    occ = OccupancyMap(img, 1.0)
    inside, outside = (30.0, 30.0), (5.0, 5.0)
    assert not occ.connected(inside, outside, 2.0)
    assert occ.connected((5.0, 5.0), (55.0, 55.0), 2.0)


def test_bad_map_arguments():
    with pytest.raises(ValueError, match="resolution"):
        OccupancyMap(np.ones((4, 4), bool), 0.0)
    with pytest.raises(ValueError, match="unknown map"):
        load_map("atlantis")


@pytest.mark.parametrize("name", sorted(BUILTIN_MAPS))
def test_builtin_maps_load_with_clear_poses_and_match_their_script(name):
    from amsv_blocks.analysis.studies.make_maps import rasterise

    sc = load_map(name)
    assert len(sc.poses) >= 3 and len(sc.targets) >= 1
    c = sc.map.clearance(np.array([p[0] for p in sc.poses]), np.array([p[1] for p in sc.poses]))
    assert (c > 60.0).all()
    assert sc.map.connected(sc.start, sc.goal, 50.0)
    # the committed PNG is what the script draws
    np.testing.assert_array_equal(sc.map.image(), rasterise(name) > 127)
    assert (~sc.map.free).sum() > 500  # there is land
