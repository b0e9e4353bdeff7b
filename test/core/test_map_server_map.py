"""map_server maps read as nav2's map_server reads them (map_io.cpp), from hand-made PGM and PNG
files: the modes, negate, the thresholds, alpha, the row order, the origin's yaw, the 0.25
pitfall of older saved maps, and bad files refused with the reason."""
import numpy as np
import pytest
from PIL import Image

from fibration_ros.core.map_server_map import load_map
from fibration_ros.core.scene import SceneError


def _pgm(path, rows, binary=True):
    rows = np.asarray(rows, dtype=np.uint8)
    height, width = rows.shape
    if binary:
        path.write_bytes(f"P5\n{width} {height}\n255\n".encode() + rows.tobytes())
    else:
        path.write_text(f"P2\n# hand-made\n{width} {height}\n255\n" + "\n".join(" ".join(map(str, r)) for r in rows))
    return path.name


def _yaml(path, image, mode="trinary", negate=0, occupied=0.65, free=0.196, origin=(0.0, 0.0, 0.0), resolution=0.1,
          extra=""):
    mode_line = "" if mode is None else f"mode: {mode}\n"
    path.write_text(f"image: {image}\n{mode_line}resolution: {resolution}\norigin: [{origin[0]}, {origin[1]}, "
                    f"{origin[2]}]\nnegate: {negate}\noccupied_thresh: {occupied}\nfree_thresh: {free}\n{extra}")
    return path


# the greys of a trinary saved map (occupied, free, unknown) and greys between
GREYS = [[0, 254, 205], [128, 200, 150]]


def test_trinary_reads_occupied_free_and_unknown_with_the_image_upside_down(tmp_path):
    _pgm(tmp_path / "map.pgm", GREYS)
    grid = load_map(_yaml(tmp_path / "map.yaml", "map.pgm")).grid
    # the image's bottom row is grid row 0; p = 1 - g/255: 0.498, 0.216, 0.412 are between the thresholds
    assert grid.data.tolist() == [[-1, -1, -1], [100, 0, -1]]
    assert (grid.width, grid.height) == (3, 2)


def test_mode_defaults_to_trinary_and_ascii_pgm_reads_the_same(tmp_path):
    _pgm(tmp_path / "map.pgm", GREYS, binary=False)
    assert load_map(_yaml(tmp_path / "map.yaml", "map.pgm", mode=None)).grid.data.tolist() == [[-1, -1, -1],
                                                                                              [100, 0, -1]]


def test_scale_maps_the_greys_between_the_thresholds_onto_0_to_100(tmp_path):
    _pgm(tmp_path / "map.pgm", GREYS)
    grid = load_map(_yaml(tmp_path / "map.yaml", "map.pgm", mode="scale")).grid
    # (p - 0.196) / (0.65 - 0.196) * 100, rounded: 128 -> 66.5 -> 67, 200 -> 4.3 -> 4, 150 -> 47.5 -> 48
    assert grid.data.tolist() == [[67, 4, 48], [100, 0, 0]]


def test_raw_takes_the_grey_itself_and_anything_above_100_is_unknown(tmp_path):
    _pgm(tmp_path / "map.pgm", [[0, 50, 100], [101, 200, 255]])
    grid = load_map(_yaml(tmp_path / "map.yaml", "map.pgm", mode="raw")).grid
    assert grid.data.tolist() == [[-1, -1, -1], [0, 50, 100]]


def test_negate_reads_white_as_occupied_and_keeps_the_thresholds(tmp_path):
    _pgm(tmp_path / "map.pgm", [[255, 1, 205]])
    grid = load_map(_yaml(tmp_path / "map.yaml", "map.pgm", negate=1)).grid
    # p = g / 255: 1.0 occupied, 0.004 free, 0.804 occupied
    assert grid.data.tolist() == [[100, 0, 100]]


def test_a_threshold_is_inclusive_at_its_value(tmp_path):
    # grey 204 is p = 0.2 exactly; grey 51 is p = 0.8
    _pgm(tmp_path / "map.pgm", [[204, 51]])
    grid = load_map(_yaml(tmp_path / "map.yaml", "map.pgm", free=0.2, occupied=0.8)).grid
    assert grid.data.tolist() == [[0, 100]]


def test_png_in_grey_and_in_grey_rgb_reads_like_pgm_and_transparency_is_unknown(tmp_path):
    _pgm(tmp_path / "map.pgm", GREYS)
    expected = load_map(_yaml(tmp_path / "pgm.yaml", "map.pgm")).grid
    grey = np.asarray(GREYS, dtype=np.uint8)
    Image.fromarray(grey, "L").save(tmp_path / "grey.png")
    Image.fromarray(np.stack([grey] * 3, axis=-1), "RGB").save(tmp_path / "rgb.png")
    assert load_map(_yaml(tmp_path / "grey.yaml", "grey.png")).grid == expected
    assert load_map(_yaml(tmp_path / "rgb.yaml", "rgb.png")).grid == expected
    alpha = np.full(grey.shape, 255, dtype=np.uint8)
    alpha[0, 0] = 254   # the occupied pixel (top left, so grid row 1), not fully opaque
    Image.fromarray(np.stack([grey, alpha], axis=-1), "LA").save(tmp_path / "alpha.png")
    assert load_map(_yaml(tmp_path / "alpha.yaml", "alpha.png")).grid.data.tolist() == [[-1, -1, -1], [-1, 0, -1]]


def test_the_origin_and_its_yaw_are_the_lower_left_pixels_pose(tmp_path):
    _pgm(tmp_path / "map.pgm", GREYS)
    grid = load_map(_yaml(tmp_path / "map.yaml", "map.pgm", origin=(2.0, 3.0, 1.0), resolution=0.05)).grid
    assert (grid.origin_x, grid.origin_y, grid.origin_yaw, grid.resolution) == (2.0, 3.0, 1.0, 0.05)
    assert np.allclose(grid.to_plane([[0.0, 0.0], [1.0, 0.0]]), [[2.0, 3.0], [2.0 + 0.05 * np.cos(1.0),
                                                                          3.0 + 0.05 * np.sin(1.0)]])


def test_the_older_savers_free_thresh_turns_unseen_cells_free_with_a_warning(tmp_path):
    _pgm(tmp_path / "map.pgm", [[0, 254, 205, 205]])
    kept = load_map(_yaml(tmp_path / "new.yaml", "map.pgm", free=0.196))
    assert kept.grid.data.tolist() == [[100, 0, -1, -1]] and not kept.warnings
    old = load_map(_yaml(tmp_path / "old.yaml", "map.pgm", free=0.25))
    assert old.grid.data.tolist() == [[100, 0, 0, 0]]   # as map_server reads it
    assert len(old.warnings) == 1 and "2 unseen cells" in old.warnings[0] and "0.196" in old.warnings[0]
    scaled = load_map(_yaml(tmp_path / "scale.yaml", "map.pgm", free=0.25, mode="scale"))
    assert not scaled.warnings


@pytest.mark.parametrize("yaml_text, message", [
    ("image: map.pgm\nresolution: 0.1\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.65\n", "missing 'free_thresh'"),
    ("image: map.pgm\nresolution: 0.1\norigin: [0, 0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.2\n",
     r"origin' must be \[x, y, yaw\]"),
    ("image: map.pgm\nmode: lethal\nresolution: 0.1\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.65\n"
     "free_thresh: 0.2\n", "'mode' must be one of trinary, scale, raw"),
    ("image: map.pgm\nresolution: 0\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.2\n",
     "resolution must be positive"),
    ("image: gone.pgm\nresolution: 0.1\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.2\n",
     "does not exist"),
    ("image: map.pgm\nresolution: 0.1\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: .nan\nfree_thresh: 0.2\n",
     "'occupied_thresh' must be a finite number"),
    ("[1, 2]", "must be a YAML mapping"),
])
def test_bad_map_files_are_refused_with_the_reason(tmp_path, yaml_text, message):
    _pgm(tmp_path / "map.pgm", GREYS)
    (tmp_path / "map.yaml").write_text(yaml_text)
    with pytest.raises(SceneError, match=message):
        load_map(tmp_path / "map.yaml")


def test_colour_and_16_bit_images_are_refused_not_guessed(tmp_path):
    colour = np.zeros((2, 2, 3), dtype=np.uint8)
    colour[0, 0] = (255, 0, 0)
    Image.fromarray(colour, "RGB").save(tmp_path / "colour.png")
    with pytest.raises(SceneError, match="in colour"):
        load_map(_yaml(tmp_path / "colour.yaml", "colour.png"))
    (tmp_path / "deep.pgm").write_bytes(b"P5\n2 1\n65535\n" + bytes([0, 1, 255, 255]))
    with pytest.raises(SceneError, match="8 bits per pixel"):
        load_map(_yaml(tmp_path / "deep.yaml", "deep.pgm"))
    (tmp_path / "junk.pgm").write_bytes(b"not an image")
    with pytest.raises(SceneError, match="cannot read map image"):
        load_map(_yaml(tmp_path / "junk.yaml", "junk.pgm"))
