"""The scene and the truck as drawn: what :func:`mjsusp.model.mjcf.build_spec` sets besides masses, joints, actuators.

The road's heightfield, the ground, the concrete's texture and the view (``assets/mjcf/scene.xml``), and the body,
wheels and cameras placed for the truck's dimensions. Nothing here has mass: the heightfield is the road that the
tire law samples (:func:`heightfield_profile` reads it back from a compiled model); the rest is visual.
"""

from __future__ import annotations

import mujoco
import numpy as np

from mjsusp.model.road import Road
from mjsusp.model.vehicle import LoadedTruck

TABLE_1_2_HUB_DROP = 0.6  # m, CG height above the hubs (Table 1.2: AC = BD), for the complex model
ROAD_HALF_WIDTH = 2.0  # m, heightfield half-width along y
ROAD_BASE = 0.2  # m, heightfield base thickness below its lowest point
FLAT_ROAD_RANGE = 1e-3  # m, elevation scale of a flat road (MuJoCo needs a positive one; the data are all 0)
VIEW_EXTENT = 10.0  # m, <statistic extent>: the truck's size, not the road's
VIEW_NEAR = 0.1  # m, near clipping distance
VIEW_FAR_MIN, VIEW_FAR_MAX = 200.0, 3000.0  # m, far clipping distance, clamped road length
GROUND_MARGIN = 50.0  # m, grass beyond each end of the road
GROUND_HALF_WIDTH = 60.0  # m
GROUND_DROP = 0.05  # m, grass below the road's lowest point
BED_FLOOR = 0.15  # m above the CG, top of the bed (visual)
HEADBOARD_SHARE = 0.45  # headboard height / bed height (visual)
RIM_SHARE, SPOKE_SHARE = 0.6, 0.3  # rim radius and spoke half-length (hub to rim edge) / wheel radius (visual)
SLAB_LENGTH = 4.5  # m, concrete slabs of the road's texture (visual)
VISUAL_CG_HEIGHT = TABLE_1_2_HUB_DROP  # m, the body is drawn as if its CG were this high above the hubs
CAMERA_TARGET_HEIGHT = 1.3  # m above the road, where the cameras look (the body's middle)
SIDE_CAMERA = (0.0, -10.5, 2.0)  # m, side camera from the truck's middle at the road (x, y, z)
CHASE_CAMERA = (-11.0, -5.0, 4.5)  # m, chase camera from the truck's middle at the road
CHASE_TARGET_AHEAD = 1.0  # m, the chase camera looks this far ahead of the truck's middle
FRONT_OVERHANG = 1.45  # m ahead of the front axle (frame rails, visual)
REAR_OVERHANG = 1.8  # m behind the rear axle (frame rails, visual)


# ------------------------------------------------------------------------------------------------------ the road


def road_elevation(road: Road) -> tuple[float, float, np.ndarray]:
    """The road as heightfield data: (lowest height m, elevation scale m, data normalised to [0, 1])."""
    lowest, highest = float(np.min(road.z)), float(np.max(road.z))
    span = highest - lowest
    if span > 0.0:
        return lowest, span, (road.z - lowest) / span
    return lowest, FLAT_ROAD_RANGE, np.zeros_like(road.z)


def set_road(spec: mujoco.MjSpec, road: Road, visuals: bool = True) -> None:
    """The heightfield: ncol = road samples along x (world x = road x), two identical rows along y; with
    ``visuals`` the ground beside it and the road's texture too."""
    lowest, scale, normalised = road_elevation(road)
    columns = road.z.size
    field = spec.hfield("road")
    field.nrow = 2
    field.ncol = columns
    field.size = [0.5 * road.length, ROAD_HALF_WIDTH, scale, ROAD_BASE]
    field.userdata = np.tile(normalised, field.nrow).tolist()  # row-major, rows bottom (y = −w) to top
    spec.geom("road").pos = [road.x0 + 0.5 * road.length, 0.0, lowest]
    if not visuals:
        return
    ground = spec.geom("ground")
    ground.pos = [road.x0 + 0.5 * road.length, 0.0, lowest - GROUND_DROP]
    ground.size = [0.5 * road.length + GROUND_MARGIN, GROUND_HALF_WIDTH, ground.size[2]]
    _set_road_texture(spec, road)


def _set_road_texture(spec: mujoco.MjSpec, road: Road) -> None:
    """The concrete texture (2 × 2 slabs) repeated along the road so that slabs are about ``SLAB_LENGTH`` long.

    The repeat count is a whole number, so that XML (which prints it with 6 digits) keeps it exactly.
    """
    repeats = max(1, round(road.length / (2.0 * SLAB_LENGTH)))
    spec.material("concrete").texrepeat = [float(repeats), 1.0]


def heightfield_profile(model: mujoco.MjModel, name: str = "road") -> tuple[np.ndarray, np.ndarray]:
    """World x of the heightfield's columns and the surface height along its first row, m.

    Elevation = geom z + data·size[2] (MuJoCo's heightfield), data as the model stores it (float32).
    """
    field = model.hfield(name)
    geom = model.geom(name)
    rows, columns = int(field.nrow[0]), int(field.ncol[0])
    half_length, _, scale, _ = (float(v) for v in field.size)
    start = int(field.adr[0])
    data = model.hfield_data[start : start + rows * columns].reshape(rows, columns)
    heights = float(geom.pos[2]) + data[0].astype(float) * scale
    x = float(geom.pos[0]) + np.linspace(-half_length, half_length, columns)
    return x, heights


def set_view(spec: mujoco.MjSpec, road: Road, start: list[float]) -> None:
    """<statistic> at the truck's ``start`` (its CG, m), and clipping planes that keep it and the road ahead in view."""
    spec.stat.extent = VIEW_EXTENT
    spec.stat.center = start
    far = min(max(road.length + GROUND_MARGIN, VIEW_FAR_MIN), VIEW_FAR_MAX)
    spec.visual.map.znear = VIEW_NEAR / VIEW_EXTENT
    spec.visual.map.zfar = far / VIEW_EXTENT
    spec.visual.map.fogstart = 0.3 * far / VIEW_EXTENT
    spec.visual.map.fogend = far / VIEW_EXTENT


# ------------------------------------------------------------------------------------------- the truck as drawn


def set_visual_layout(spec: mujoco.MjSpec, truck: LoadedTruck, hub_drop: float, hub_height: float) -> None:
    """The body drawn ``VISUAL_CG_HEIGHT`` above the hubs; rails, cab, bed and cargo placed for the truck (visual).

    Moves only geoms, frames without bodies and cameras: no mass, inertia or joint changes.
    """
    cargo_parameters = truck.vehicle.cargo
    lift = VISUAL_CG_HEIGHT - hub_drop  # the body frame's height above the pitch axis (chassis origin)
    spec.frame("body_frame").pos = [0.0, 0.0, lift]
    spec.frame("cab_frame").pos = [truck.cg_to_front, 0.0, 0.0]
    spec.frame("rear_body_frame").pos = [-truck.cg_to_rear, 0.0, 0.0]
    front_end, rear_end = _body_ends(truck)
    rails = spec.geom("frame_rails")
    rails.pos = [0.5 * (front_end + rear_end), 0.0, rails.pos[2]]
    rails.size = [0.5 * (front_end - rear_end), rails.size[1], rails.size[2]]

    spec.frame("bed_frame").pos = [cargo_parameters.cg_from_rear_axle - truck.cg_to_rear, 0.0, 0.0]
    half_length = 0.5 * cargo_parameters.bed_length
    for name in ("bed", "bed_side_left", "bed_side_right"):
        board = spec.geom(name)
        board.size = [half_length, board.size[1], board.size[2]]
    headboard = spec.geom("headboard")
    headboard.size = [headboard.size[0], headboard.size[1], 0.5 * HEADBOARD_SHARE * cargo_parameters.bed_height]
    headboard.pos = [half_length - headboard.size[0], 0.0, BED_FLOOR + headboard.size[2]]
    for side in ("left", "right"):
        light = spec.geom(f"tail_light_{side}")
        light.pos = [-half_length - light.size[0], light.pos[1], light.pos[2]]
    block = spec.geom("cargo_block")  # in the cargo body (at the pitch axis's height): on the bed as drawn
    block.pos = [0.0, 0.0, lift + BED_FLOOR + block.size[2]]
    _set_cameras(spec, truck, hub_drop, hub_height)


def _body_ends(truck: LoadedTruck) -> tuple[float, float]:
    """x of the bumper and of the frame's rear end from the CG, m."""
    return truck.cg_to_front + FRONT_OVERHANG, -truck.cg_to_rear - REAR_OVERHANG


def _set_cameras(spec: mujoco.MjSpec, truck: LoadedTruck, hub_drop: float, hub_height: float) -> None:
    """``side`` and ``chase`` placed from the truck's middle and aimed at its body (chassis frame, m)."""
    front_end, rear_end = _body_ends(truck)
    middle = 0.5 * (front_end + rear_end)
    road = -(hub_height + hub_drop)  # the road's height in the chassis frame at rest
    target = np.array([middle, 0.0, road + CAMERA_TARGET_HEIGHT])
    for name, offset, ahead in (("side", SIDE_CAMERA, 0.0), ("chase", CHASE_CAMERA, CHASE_TARGET_AHEAD)):
        position = np.array([middle + offset[0], offset[1], road + offset[2]])
        camera = spec.camera(name)
        camera.pos = position
        camera.alt.type = mujoco.mjtOrientation.mjORIENTATION_QUAT
        camera.quat = _look_at(position, target + [ahead, 0.0, 0.0])


def _look_at(position: np.ndarray, target: np.ndarray) -> np.ndarray:
    """The quaternion of a camera at ``position`` looking at ``target``, the image's up towards +z."""
    forward = (target - position) / np.linalg.norm(target - position)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    rotation = np.column_stack([right, np.cross(right, forward), -forward])  # MuJoCo's camera looks along −z
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, rotation.ravel())
    return quat


def set_wheel_visuals(spec: mujoco.MjSpec, axle: str, radius: float) -> None:
    """Tire, rim and spoke geoms of ``axle``'s wheel scaled to its radius (m); widths kept.

    The spoke runs from the hub outwards on one side only, so that the wheel's turning reads at video rates.
    """
    for side in ("left", "right"):
        tire, rim, spoke = (spec.geom(f"{part}_{axle}_{side}") for part in ("tire", "rim", "spoke"))
        tire.size = [radius, tire.size[1], 0.0]
        rim.size = [RIM_SHARE * radius, rim.size[1], 0.0]
        spoke.size = [SPOKE_SHARE * radius, spoke.size[1], spoke.size[2]]
        spoke.pos = [SPOKE_SHARE * radius, spoke.pos[1], spoke.pos[2]]
