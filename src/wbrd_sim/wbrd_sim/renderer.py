"""The twin's renderer (what the twin's side camera sees): TinyRenderer images and the matching
world -> pixel projection. (The camera NODE, which turns images into measurements, is
``wbrd_vision.camera_node``.)

No rclpy, so the vision tests can render twin frames directly::

    from wbrd_sim.renderer import render_pose
    image, marker_px = render_pose([-0.7, 0, 1.4, 0, -0.7], width=640, height=480)

Camera parameters come from ``config/sim.yaml`` ``camera:`` (side view from -y, optical axis
perpendicular to the robot's plane, image x = world +x, image y = down). Pixel coordinates
follow the numpy convention: the centre of pixel ``image[r, c]`` is ``(u, v) = (c, r)``, so
the centroid of a mask's pixel indices is directly comparable to :meth:`Renderer.project`.

``camera.follow: dolly`` puts the camera on a rail along world x: :meth:`Renderer.follow`
(called by the twin before each render) moves eye and target by how far the middle of the
chain has moved along x since the first frame, so the robot keeps its first-frame framing over
any number of gait cycles. The distance to the robot's plane, hence the image scale, does not
change, and joint angles are relative, so the vision needs no recalibration as it moves.

``camera.roi`` (speed, issue 13 item 6): TinyRenderer's cost is per pixel (~0.15 us/px), and
the robot covers ~6 % of a 320x240 frame. So only the robot's box is rendered -- its links'
bounds widened by ``camera.roi_margin``, projected to a pixel rectangle -- through the
off-axis frustum of exactly that rectangle of the full image (``computeProjectionMatrix``
with the sub-window's left/right/bottom/top on the near plane: same intrinsics, same pixel
centres, so the same pixels as a full render, tested bit for bit), pasted on a background of
the static scene (bodies without joints and mass: the floor) rendered once in a private
client. The dolly moves along x only and a uniform axis-aligned slab that spans the view
along x looks the same from every x, so the background is re-used while every static body
spans ``eye_x +- far tan(hfov / 2)``; otherwise (or for static meshes) frames are rendered
in full.

Robot-only ROI (speed, issue 11): rasterising the floor slab is ~60 % of an ROI render (its
clipped triangles each cover the whole box), and the background already holds it. So when
:meth:`Renderer.render` is given the plant (``source``: ``cid``, ``body``, ``joints``, ``urdf``)
and the robot is the only moving body, the box is rendered in a private *mirror* client that
holds the same URDF alone (its base pose and joint angles copied from the plant each frame:
the same link transforms) and composited over the background with TinyRenderer's own depth
rule: a robot pixel wins where its depth is in front of the background's (the floor's) depth,
the background stays elsewhere. Where a robot pixel's depth is within ``_DEPTH_TIE`` of the
floor's (a surface touching the floor at a pixel centre, where rounding could decide) the
frame falls back to the full-scene ROI render, so the pixels are those of the full-scene ROI
render (checked frame for frame over whole runs).

``camera.supersample`` S > 1 (anti-aliasing): TinyRenderer samples one point per pixel, so
marker edges are hard steps and a disc's centroid moves in steps of the pixel grid (~0.1 px
std at 320x240, 0.4-0.6 deg of joint angle). Every render is then made at S x the width and
height (the background, its depth and the ROI too; the robot-only composite is made on that
raster) and each S x S block is averaged (rounded), as a camera's pixel integrates the light
over its area. The raster's window is moved by (S - 1) / 2 raster pixels so that a block's
mean sample is the output pixel's centre: :meth:`Renderer.project` holds unchanged (tested).
"""

from __future__ import annotations

import os
import tempfile
from typing import Any, Mapping, Optional, Sequence, Tuple

import numpy as np
import pybullet as pb

from .params import CameraParams, load_sim_params, sim_config
from .plant import Plant


class Renderer:
    """A pinhole camera as pybullet's view/projection matrices (OpenGL convention)."""

    @classmethod
    def from_params(
        cls, params: Mapping[str, Any], width: Optional[int] = None, height: Optional[int] = None
    ) -> Renderer:
        """From nested twin parameters (``camera`` section validated by its schema)."""
        return cls(sim_config(params).camera, width, height)

    def __init__(self, cam: CameraParams, width: Optional[int] = None, height: Optional[int] = None):
        self.width = int(width if width is not None else cam.width)
        self.height = int(height if height is not None else cam.height)
        if self.width <= 0 or self.height <= 0:
            raise ValueError("camera width and height must be > 0")
        self.fov = cam.fov_deg
        self.eye = list(cam.eye)
        self.target = list(cam.target)
        self.near = cam.near
        self.far = cam.far
        self.light = list(cam.light_direction)
        self.noise_std = cam.noise_std
        self.mode = cam.follow
        self.roi = bool(cam.roi)
        self.roi_margin = float(cam.roi_margin)
        self.ss = int(cam.supersample)  # S: TinyRenderer renders S x W by S x H, averaged per block
        self._bg: Optional[np.ndarray] = None  # background (static scene), HxWx3
        self._bg_raster: Optional[np.ndarray] = None  # the same at S x the size (S > 1)
        self._bg_depth: Optional[np.ndarray] = None  # its depth buffer, (S H) x (S W) float32
        self._bg_client: Optional[int] = None  # the client it was rendered for
        self._static: Optional[list] = None  # static bodies' visual shapes and bounds
        self._dynamic: list = []  # bodies rendered in the ROI
        self._dyn_links: list = []  # (body, link indices) of those, for their bounds
        self._mirror: Optional[Tuple[int, int, Any]] = None  # (client, body, source key)
        self._mirror_cid: Optional[int] = None  # private client: background, then mirror
        self._top = self.near * float(np.tan(np.radians(self.fov) / 2.0))
        self._right = self._top * self.width / self.height
        self._eye0, self._target0 = list(cam.eye), list(cam.target)
        self._mid0: Optional[float] = None
        self.proj = pb.computeProjectionMatrixFOV(self.fov, self.width / self.height, self.near, self.far)
        # pybullet matrices are column-major 4x4.
        self._P = np.asarray(self.proj, float).reshape(4, 4).T
        # what TinyRenderer is given for a whole frame: the same frustum, S x the pixels
        self._proj_full = self.proj if self.ss == 1 else self._window(0, self.width, 0, self.height)
        self._look()

    def _window(self, c0: int, c1: int, r0: int, r1: int):
        """Projection of the sub-window [c0, c1) x [r0, r1) (output pixels) of the full
        frustum, for a render of S x its size (the inverse of project(): u = (x_ndc + 1) W / 2,
        v = (1 - y_ndc) H / 2 - 1). With S > 1 the window moves by (S - 1) / 2 raster pixels
        (left, and down), so that the mean of each S x S block of raster samples is the
        output pixel's centre and project() holds for the averaged image too."""
        S = self.ss
        sx, sy = 2.0 * self._right / (S * self.width), 2.0 * self._top / (S * self.height)
        d = 0.5 * (S - 1)
        return pb.computeProjectionMatrix(
            -self._right + (S * c0 - d) * sx,
            -self._right + (S * c1 - d) * sx,
            self._top - (S * r1 + d) * sy,
            self._top - (S * r0 + d) * sy,
            self.near,
            self.far,
        )

    def _down(self, raster: np.ndarray) -> np.ndarray:
        """Mean of each S x S block (rounded), HxWx3 uint8; the image itself when S = 1."""
        S = self.ss
        if S == 1:
            return raster
        h, w = raster.shape[0] // S, raster.shape[1] // S
        tot = raster.reshape(h, S, w, S, 3).sum(axis=(1, 3), dtype=np.uint32)
        return ((tot + (S * S) // 2) // (S * S)).astype(np.uint8)

    def _look(self) -> None:
        self.view = pb.computeViewMatrix(self.eye, self.target, [0, 0, 1])
        self._V = np.asarray(self.view, float).reshape(4, 4).T
        self._PV = self._P @ self._V  # (what P @ V @ h evaluates first)

    def close(self) -> None:
        """Disconnect the private (background / mirror) client, if any."""
        cid, self._mirror_cid, self._mirror = self._mirror_cid, None, None
        if cid is not None and pb.isConnected(cid):
            pb.disconnect(cid)

    def __del__(self):  # pragma: no cover - best effort
        try:
            self.close()
        except Exception:
            pass

    @property
    def offset_x(self) -> float:
        """How far the dolly has moved along world x since the first frame, m."""
        return float(self.eye[0] - self._eye0[0])

    def follow(self, marker_points) -> None:
        """Dolly mode: move along x with the chain's middle (rear and front tip markers,
        world (7, 3)); fixed mode: nothing."""
        if self.mode != "dolly":
            return
        pts = np.asarray(marker_points, float)
        mid = float(0.5 * (pts[0, 0] + pts[-1, 0]))
        if self._mid0 is None:
            self._mid0 = mid
        dx = mid - self._mid0
        self.eye = [self._eye0[0] + dx] + self._eye0[1:]
        self.target = [self._target0[0] + dx] + self._target0[1:]
        self._look()

    def project(self, points) -> np.ndarray:
        """World points (N, 3) -> pixel coordinates (N, 2) as (u = column, v = row)."""
        pts = np.atleast_2d(np.asarray(points, float))
        h = np.hstack([pts, np.ones((len(pts), 1))])
        clip = (self._PV @ h.T).T
        ndc = clip[:, :3] / clip[:, 3:4]
        # TinyRenderer samples pixel (x, y_up) at integer viewport coordinates and stores
        # row = H - 1 - y_up (measured: centroids of rendered discs match to ~0.1 px).
        u = (ndc[:, 0] + 1.0) * 0.5 * self.width
        v = (1.0 - ndc[:, 1]) * 0.5 * self.height - 1.0
        return np.stack([u, v], axis=1)

    def render(
        self, client: int, rng: Optional[np.random.Generator] = None, source: Any = None
    ) -> np.ndarray:
        """HxWx3 uint8 RGB of the scene in pybullet client ``client`` (TinyRenderer); with
        ``camera.roi`` only the robot's box is rendered (module docstring), same pixels.
        ``source``: the plant whose robot is in ``client`` (``cid``, ``body``, ``joints``,
        ``urdf``): lets the box be rendered robot-only (module docstring), same pixels."""
        img = self._render_roi(client, source) if self.roi else None
        if img is None:
            S = self.ss
            img = self._down(self._tiny(client, S * self.width, S * self.height, self._proj_full))
        if self.noise_std > 0 and rng is not None:
            noisy = img.astype(np.float32) + rng.normal(0.0, self.noise_std, img.shape)
            img = np.clip(np.rint(noisy), 0, 255).astype(np.uint8)
        return np.ascontiguousarray(img)

    def _tiny(self, client: int, width: int, height: int, proj) -> np.ndarray:
        _, _, rgba, _, _ = pb.getCameraImage(
            width,
            height,
            self.view,
            proj,
            shadow=0,
            lightDirection=self.light,
            renderer=pb.ER_TINY_RENDERER,
            flags=pb.ER_NO_SEGMENTATION_MASK,
            physicsClientId=client,
        )
        return np.asarray(rgba, np.uint8).reshape(height, width, 4)[:, :, :3]

    def roi_box(self, client: int) -> Optional[Tuple[int, int, int, int]]:
        """Pixel rectangle (c0, c1, r0, r1) (half-open) holding every non-static body of
        ``client``: the union of its links' bounds + ``roi_margin``, projected; None if
        nothing of it is in front of the camera."""
        # min / max are exact, so plain floats give the same box as numpy, cheaper (per frame)
        inf = float("inf")
        lx = ly = lz = inf
        hx = hy = hz = -inf
        aabb = pb.getAABB
        for b, links in self._dyn_links:
            for li in links:
                a, z = aabb(b, li, physicsClientId=client)
                lx, ly, lz = min(lx, a[0]), min(ly, a[1]), min(lz, a[2])
                hx, hy, hz = max(hx, z[0]), max(hy, z[1]), max(hz, z[2])
        if not (-inf < lx < inf and -inf < ly < inf and -inf < lz < inf):
            return None
        m = self.roi_margin
        lx, ly, lz, hx, hy, hz = lx - m, ly - m, lz - m, hx + m, hy + m, hz + m
        corners = np.array([[x, y, z] for x in (lx, hx) for y in (ly, hy) for z in (lz, hz)])
        h = np.hstack([corners, np.ones((8, 1))])
        clip = (self._PV @ h.T).T
        if np.any(clip[:, 3] <= self.near):
            return None  # the box reaches behind the camera: render in full
        uv = self.project(corners)
        c0 = max(0, int(np.floor(uv[:, 0].min())) - 1)
        c1 = min(self.width, int(np.ceil(uv[:, 0].max())) + 2)
        r0 = max(0, int(np.floor(uv[:, 1].min())) - 1)
        r1 = min(self.height, int(np.ceil(uv[:, 1].max())) + 2)
        if c1 - c0 < 1 or r1 - r0 < 1:
            return (0, 0, 0, 0)
        return c0, c1, r0, r1

    def _render_roi(self, client: int, source: Any = None) -> Optional[np.ndarray]:
        """The ROI render pasted on the background, or None where a full render is needed."""
        if self._bg_client != client:
            self._bg, self._bg_raster, self._bg_depth, self._bg_client = None, None, None, client
            self._mirror = None
            self._scan(client)
        if self._static is None or not self._background_valid():
            return None
        if self._bg is None:
            self._bg = self._render_background(client)
            if source is None:
                self.close()  # no robot-only mirror to keep the private client for
            if self._bg is None:
                return None
        box = self.roi_box(client)
        if box is None:
            return None
        c0, c1, r0, r1 = box
        img = self._bg.copy()
        if c1 > c0 and r1 > r0:
            # the sub-window [c0, c1) x [r0, r1) of the full frustum, on the near plane
            proj = self._window(c0, c1, r0, r1)
            S = self.ss
            R0, R1, C0, C1 = S * r0, S * r1, S * c0, S * c1  # the raster's window
            if S == 1:
                block = img[r0:r1, c0:c1]  # a view: composited in place
            else:
                assert self._bg_raster is not None
                block = self._bg_raster[R0:R1, C0:C1].copy()
            depth = self._bg_depth[R0:R1, C0:C1]
            if source is not None and self._robot_only(block, source, proj, depth):
                if S > 1:
                    img[r0:r1, c0:c1] = self._down(block)
            else:
                img[r0:r1, c0:c1] = self._down(self._tiny(client, C1 - C0, R1 - R0, proj))
        return img

    # a robot pixel this close to the floor's depth (normalised depth buffer, ~1e-7 per ulp
    # at these depths; 1e-5 is ~0.3 mm along the ray here) is left to the full-scene render
    _DEPTH_TIE = 1e-5

    def _robot_only(self, block: np.ndarray, source: Any, proj, bg_depth: np.ndarray) -> bool:
        """Paste the box rendered robot-only in the mirror client over ``block`` (the
        background's raster pixels of the box, depth ``bg_depth``) by depth; False
        (``block`` untouched) where that is not known to give the full-scene ROI render's
        pixels: no mirror, or a robot pixel at the floor's depth."""
        mirror = self._mirror_for(source)
        if mirror is None:
            return False
        mc, mb = mirror
        c, b = source.cid, source.body
        pos, orn = pb.getBasePositionAndOrientation(b, physicsClientId=c)
        pb.resetBasePositionAndOrientation(mb, pos, orn, physicsClientId=mc)
        for j, st in zip(source.joints, pb.getJointStates(b, source.joints, physicsClientId=c)):
            pb.resetJointState(mb, j, st[0], 0.0, physicsClientId=mc)
        h, w = block.shape[:2]
        _, _, rgba, depth, seg = pb.getCameraImage(
            w,
            h,
            self.view,
            proj,
            shadow=0,
            lightDirection=self.light,
            renderer=pb.ER_TINY_RENDERER,
            physicsClientId=mc,
        )
        # depth - background depth where the robot is, +inf elsewhere
        gap = np.asarray(depth, np.float32).reshape(h, w) - bg_depth
        gap[np.asarray(seg).reshape(h, w) < 0] = np.inf
        if np.abs(gap).min() <= self._DEPTH_TIE:
            return False
        front = (gap < 0)[:, :, None]
        np.copyto(block, np.asarray(rgba, np.uint8).reshape(h, w, 4)[:, :, :3], where=front)
        return True

    def _mirror_for(self, source: Any) -> Optional[Tuple[int, int]]:
        """(client, body) of the private mirror of ``source``'s robot: created once (in the
        background's client, emptied) when the robot is the only moving body and the copy's
        visual shapes equal the original's; else None."""
        urdf = getattr(source, "urdf", None)
        key = (source.cid, source.body, urdf)  # (a later plant may reuse a closed one's client id)
        if self._mirror is not None and self._mirror[2] == key:
            return self._mirror[:2] if self._mirror[0] >= 0 else None
        self._mirror = (-1, -1, key)  # tried for this source: no mirror unless set below
        if (
            urdf is None
            or self._mirror_cid is None
            or self._bg_depth is None
            or self._dynamic != [source.body]
            or source.cid != self._bg_client
        ):
            return None
        mc = self._mirror_cid
        pb.resetSimulation(physicsClientId=mc)
        fd, path = tempfile.mkstemp(suffix=".urdf", prefix="wbrd_mirror_")
        try:
            with os.fdopen(fd, "w") as fh:
                fh.write(urdf)
            mb = pb.loadURDF(
                path, useFixedBase=False, flags=pb.URDF_USE_INERTIA_FROM_FILE, physicsClientId=mc
            )
        finally:
            os.unlink(path)
        same = [v[1:] for v in pb.getVisualShapeData(mb, physicsClientId=mc)] == [
            v[1:] for v in pb.getVisualShapeData(source.body, physicsClientId=source.cid)
        ]  # (v[0]: the body's id)
        if not same or pb.getNumJoints(mb, physicsClientId=mc) != len(self._dyn_links[0][1]) - 1:
            return None
        self._mirror = (mc, mb, key)
        return mc, mb

    _COPYABLE = (pb.GEOM_BOX, pb.GEOM_PLANE)

    def _scan(self, client: int) -> None:
        """Split the scene into static bodies (no joints, no mass: copied into the
        background) and the rest (rendered in the ROI). Static meshes etc.: no ROI."""
        self._static, self._dynamic, self._dyn_links = [], [], []
        for i in range(pb.getNumBodies(physicsClientId=client)):
            b = pb.getBodyUniqueId(i, physicsClientId=client)
            mass = pb.getDynamicsInfo(b, -1, physicsClientId=client)[0]
            nj = pb.getNumJoints(b, physicsClientId=client)
            if nj > 0 or mass > 0:
                self._dynamic.append(b)
                self._dyn_links.append((b, range(-1, nj)))
                continue
            pos, orn = pb.getBasePositionAndOrientation(b, physicsClientId=client)
            for v in pb.getVisualShapeData(b, physicsClientId=client):
                geom, dims, lpos, lorn, rgba = v[2], v[3], v[5], v[6], v[7]
                axis_aligned = np.allclose(np.abs(orn), (0, 0, 0, 1)) and np.allclose(
                    np.abs(lorn), (0, 0, 0, 1)
                )
                if geom not in self._COPYABLE or not axis_aligned:
                    self._static = None
                    return
                x = pos[0] + lpos[0]  # the visual's x extent (the collision shape may differ)
                xr = (-np.inf, np.inf) if geom == pb.GEOM_PLANE else (x - 0.5 * dims[0], x + 0.5 * dims[0])
                self._static.append((geom, dims, lpos, lorn, rgba, pos, orn, xr))

    def _background_valid(self) -> bool:
        """Every static body spans the view along x (its look does not depend on the dolly)."""
        half = self.far * float(np.tan(np.radians(self.fov) / 2.0)) * self.width / self.height
        x = self.eye[0]
        if abs(self.target[0] - x) > 1e-12 or abs(self._eye0[1] - self.eye[1]) > 1e-12:
            return False  # not looking perpendicular to x / not a pure x move
        return all(xr[0] <= x - half and xr[1] >= x + half for *_, xr in self._static or [])

    def _render_background(self, client: int) -> Optional[np.ndarray]:
        """The static bodies alone, in a private DIRECT client, at the current pose (the
        client is kept for the robot-only mirror, emptied first; its depth buffer too)."""
        if self._mirror_cid is None or not pb.isConnected(self._mirror_cid):
            self._mirror_cid = pb.connect(pb.DIRECT)  # (a new client is empty)
        else:
            pb.resetSimulation(physicsClientId=self._mirror_cid)
        bc = self._mirror_cid
        ok = False
        try:
            for geom, dims, lpos, lorn, rgba, pos, orn, _ in self._static or []:
                if geom == pb.GEOM_BOX:
                    vis = pb.createVisualShape(
                        geom,
                        halfExtents=[0.5 * d for d in dims],
                        visualFramePosition=lpos,
                        visualFrameOrientation=lorn,
                        rgbaColor=rgba,
                        physicsClientId=bc,
                    )
                else:
                    vis = pb.createVisualShape(
                        geom,
                        visualFramePosition=lpos,
                        visualFrameOrientation=lorn,
                        rgbaColor=rgba,
                        physicsClientId=bc,
                    )
                pb.createMultiBody(0, -1, vis, basePosition=pos, baseOrientation=orn, physicsClientId=bc)
            W, H = self.ss * self.width, self.ss * self.height
            _, _, rgba, depth, _ = pb.getCameraImage(
                W,
                H,
                self.view,
                self._proj_full,
                shadow=0,
                lightDirection=self.light,
                renderer=pb.ER_TINY_RENDERER,
                flags=pb.ER_NO_SEGMENTATION_MASK,
                physicsClientId=bc,
            )
            self._bg_depth = np.asarray(depth, np.float32).reshape(H, W).copy()
            raster = np.asarray(rgba, np.uint8).reshape(H, W, 4)[:, :, :3].copy()
            self._bg_raster = raster if self.ss > 1 else None
            ok = True
            return self._down(raster)  # (a fresh array when S > 1: the raster is kept)
        finally:
            if not ok:
                self.close()


_POSE_PLANT = None


def render_pose(
    joint_angles: Sequence[float],
    width: int = 640,
    height: int = 480,
    params: Optional[Mapping[str, Any]] = None,
    base_xyz: Sequence[float] = (0.0, 0.0, None),
    pitch: float = 0.0,
) -> Tuple[np.ndarray, np.ndarray]:
    """Render the twin at ``joint_angles`` (rad, body numbering) lying on the floor.

    link_1 (rear end) rests on the floor with its rear tip at ``base_xyz`` (x, y; z default
    = cups on the floor) and pitch ``pitch`` rad. Returns ``(image HxWx3 uint8 RGB,
    marker_pixels (7, 2) as (u, v))`` for the markers rear tip, joint 1..5, front tip.
    ``params`` default: config/ (load_sim_params()); a plant is cached per process.
    """
    global _POSE_PLANT
    if params is not None:
        plant = Plant.from_params(params)
        try:
            return _render(plant, joint_angles, width, height, base_xyz, pitch)
        finally:
            plant.close()
    if _POSE_PLANT is None:
        _POSE_PLANT = Plant.from_params(load_sim_params())
    return _render(_POSE_PLANT, joint_angles, width, height, base_xyz, pitch)


def _render(plant, q, width, height, base_xyz, pitch):
    plant.set_pose(q, base_xyz=base_xyz, pitch=pitch)
    cam = Renderer(plant.cfg.camera, width, height)
    return cam.render(plant.cid), cam.project(plant.marker_points())
