"""Egocentric RGB, depth and instance frames by rasterising the scene's boxes.

Why rasterise and not ray-march a heightfield: the scene *is* a few hundred
axis-aligned boxes, and a pitched pinhole camera (LookDown 30°/60°) breaks the
column-per-ray shortcut of heightfield renderers. Drawing each visible box
face as a convex polygon, with the exact per-pixel planar depth of that face
(``z = d / (n · r)`` for the pixel's ray ``r``), gives a true pinhole image
at any pitch: back-projecting a pixel's depth with the published intrinsics
lands on the surface it shows. Faces are back-face culled, boxes frustum
culled, polygons clipped at the near plane and filled by scanlines, all in
one numba kernel.

Conventions: camera coordinates are x right, y up, z forward; pixel (u, v)
has its centre at (u + 0.5, v + 0.5); ``u = cx + f·x/z``, ``v = cy − f·y/z``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba as nb
import numpy as np

NEAR = 0.02  # metres; the near clipping plane
FAR_DEPTH = 20.0  # depth reported where nothing is hit (never inside a closed house)

PATTERN_NONE = 0
PATTERN_FLOOR = 1  # 0.5 m checker modulation, so motion reads in the picture

# face order: -x, +x, -y, +y, -z, +z ; shading factor per face
_FACE_SHADE = np.array([0.78, 0.84, 0.55, 1.0, 0.66, 0.72], dtype=np.float32)


@dataclass
class SceneArrays:
    """The boxes to draw, as flat arrays (what the kernel consumes).

    ``boxes[i] = (x0, y0, z0, x1, y1, z1)``; ``ids[i]`` is the instance id
    written to the segmentation frame (0 for structure); ``colors[i]`` is RGB
    0-255; ``patterns[i]`` selects a surface pattern.
    """

    boxes: np.ndarray  # (N, 6) float32
    ids: np.ndarray  # (N,) int32
    colors: np.ndarray  # (N, 3) float32
    patterns: np.ndarray  # (N,) int32

    @classmethod
    def empty(cls) -> SceneArrays:
        return cls(
            np.zeros((0, 6), np.float32),
            np.zeros(0, np.int32),
            np.zeros((0, 3), np.float32),
            np.zeros(0, np.int32),
        )


@nb.njit(cache=True, inline="always")
def _to_cam(px, py, pz, cam, cy_, sy_, cp_, sp_):  # type: ignore[no-untyped-def]
    dx = px - cam[0]
    dy = py - cam[1]
    dz = pz - cam[2]
    xr = dx * cy_ - dz * sy_
    zf = dx * sy_ + dz * cy_
    zc = zf * cp_ - dy * sp_
    yc = dy * cp_ + zf * sp_
    return xr, yc, zc


@nb.njit(cache=True)
def _render_kernel(  # type: ignore[no-untyped-def]
    boxes, ids, colors, patterns, face_shade, cam, yaw, pitch, width, height, f, cx, cy,
    depth, inst, rgb, prim, order,
):
    cy_ = math.cos(yaw)
    sy_ = math.sin(yaw)
    cp_ = math.cos(pitch)
    sp_ = math.sin(pitch)
    depth[:, :] = np.inf
    inst[:, :] = 0
    polyx = np.empty(12, np.float64)
    polyy = np.empty(12, np.float64)
    polyz = np.empty(12, np.float64)
    clipx = np.empty(12, np.float64)
    clipy = np.empty(12, np.float64)
    clipz = np.empty(12, np.float64)
    su = np.empty(12, np.float64)
    sv = np.empty(12, np.float64)
    cornx = np.empty(8, np.float64)
    corny = np.empty(8, np.float64)
    cornz = np.empty(8, np.float64)
    tx = (width * 0.5) / f
    ty = (height * 0.5) / f
    for bi in range(order.shape[0]):
        b = order[bi]
        x0 = boxes[b, 0]
        y0 = boxes[b, 1]
        z0 = boxes[b, 2]
        x1 = boxes[b, 3]
        y1 = boxes[b, 4]
        z1 = boxes[b, 5]
        # --- frustum cull on the 8 corners
        k = 0
        for ix in range(2):
            for iy in range(2):
                for iz in range(2):
                    a, bb, c = _to_cam(x1 if ix else x0, y1 if iy else y0, z1 if iz else z0, cam, cy_, sy_, cp_, sp_)
                    cornx[k] = a
                    corny[k] = bb
                    cornz[k] = c
                    k += 1
        all_near = True
        all_r = True
        all_l = True
        all_u = True
        all_d = True
        for k in range(8):
            if cornz[k] >= NEAR:
                all_near = False
            if cornx[k] <= tx * cornz[k]:
                all_r = False
            if cornx[k] >= -tx * cornz[k]:
                all_l = False
            if corny[k] <= ty * cornz[k]:
                all_u = False
            if corny[k] >= -ty * cornz[k]:
                all_d = False
        if all_near or all_r or all_l or all_u or all_d:
            continue
        for face in range(6):
            # back-face cull in world coordinates
            if face == 0 and not cam[0] < x0:
                continue
            if face == 1 and not cam[0] > x1:
                continue
            if face == 2 and not cam[1] < y0:
                continue
            if face == 3 and not cam[1] > y1:
                continue
            if face == 4 and not cam[2] < z0:
                continue
            if face == 5 and not cam[2] > z1:
                continue
            # the face's 4 corners (corner index bits: x<<2 | y<<1 | z)
            if face == 0:
                c0, c1, c2, c3 = 0, 1, 3, 2
            elif face == 1:
                c0, c1, c2, c3 = 4, 6, 7, 5
            elif face == 2:
                c0, c1, c2, c3 = 0, 4, 5, 1
            elif face == 3:
                c0, c1, c2, c3 = 2, 3, 7, 6
            elif face == 4:
                c0, c1, c2, c3 = 0, 2, 6, 4
            else:
                c0, c1, c2, c3 = 1, 5, 7, 3
            polyx[0] = cornx[c0]
            polyy[0] = corny[c0]
            polyz[0] = cornz[c0]
            polyx[1] = cornx[c1]
            polyy[1] = corny[c1]
            polyz[1] = cornz[c1]
            polyx[2] = cornx[c2]
            polyy[2] = corny[c2]
            polyz[2] = cornz[c2]
            polyx[3] = cornx[c3]
            polyy[3] = corny[c3]
            polyz[3] = cornz[c3]
            n = 4
            # --- clip against z >= NEAR (Sutherland-Hodgman)
            m = 0
            for i in range(n):
                j = (i + 1) % n
                ain = polyz[i] >= NEAR
                bin_ = polyz[j] >= NEAR
                if ain:
                    clipx[m] = polyx[i]
                    clipy[m] = polyy[i]
                    clipz[m] = polyz[i]
                    m += 1
                if ain != bin_:
                    t = (NEAR - polyz[i]) / (polyz[j] - polyz[i])
                    clipx[m] = polyx[i] + t * (polyx[j] - polyx[i])
                    clipy[m] = polyy[i] + t * (polyy[j] - polyy[i])
                    clipz[m] = NEAR
                    m += 1
            if m < 3:
                continue
            # plane of the face in camera coordinates: n . p = dd
            e1x = clipx[1] - clipx[0]
            e1y = clipy[1] - clipy[0]
            e1z = clipz[1] - clipz[0]
            e2x = clipx[2] - clipx[0]
            e2y = clipy[2] - clipy[0]
            e2z = clipz[2] - clipz[0]
            nx = e1y * e2z - e1z * e2y
            ny = e1z * e2x - e1x * e2z
            nz = e1x * e2y - e1y * e2x
            dd = nx * clipx[0] + ny * clipy[0] + nz * clipz[0]
            if abs(dd) < 1e-12:
                continue  # edge-on
            # inverse depth is affine in pixel coordinates: 1/z = A u + B v + C
            ia = nx / (f * dd)
            ib = -ny / (f * dd)
            ic = (nz - nx * cx / f + ny * cy / f) / dd
            vmin = 1e18
            vmax = -1e18
            for i in range(m):
                su[i] = cx + f * clipx[i] / clipz[i]
                sv[i] = cy - f * clipy[i] / clipz[i]
                if sv[i] < vmin:
                    vmin = sv[i]
                if sv[i] > vmax:
                    vmax = sv[i]
            r0 = max(int(math.ceil(vmin - 0.5)), 0)
            r1 = min(int(math.ceil(vmax - 0.5)), height)
            oid = ids[b]
            pid = b * 6 + face
            for r in range(r0, r1):
                vc = r + 0.5
                ul = 1e18
                ur = -1e18
                for i in range(m):
                    j = (i + 1) % m
                    va = sv[i]
                    vb = sv[j]
                    if (va <= vc < vb) or (vb <= vc < va):
                        t = (vc - va) / (vb - va)
                        u = su[i] + t * (su[j] - su[i])
                        if u < ul:
                            ul = u
                        if u > ur:
                            ur = u
                if ul > ur:
                    continue
                q0 = max(int(math.ceil(ul - 0.5)), 0)
                q1 = min(int(math.ceil(ur - 0.5)), width)
                base = ib * vc + ic
                for q in range(q0, q1):
                    inv = ia * (q + 0.5) + base
                    if inv <= 0.0:
                        continue
                    z = 1.0 / inv
                    if z < depth[r, q]:
                        depth[r, q] = z
                        inst[r, q] = oid
                        prim[r, q] = pid
    # --- deferred shading: each pixel is coloured once, whatever the overdraw
    for r in range(height):
        vc = r + 0.5
        for q in range(width):
            z = depth[r, q]
            if z == np.inf:
                depth[r, q] = FAR_DEPTH
                rgb[r, q, 0] = 20
                rgb[r, q, 1] = 20
                rgb[r, q, 2] = 28
                continue
            b = prim[r, q] // 6
            face = prim[r, q] - b * 6
            k = face_shade[face] * (0.72 + 0.28 / (1.0 + 0.22 * z))
            if patterns[b] == PATTERN_FLOOR and face == 3:
                # world point of this pixel, for a checker of 0.5 m tiles
                xc = z * (q + 0.5 - cx) / f
                yc = -z * (vc - cy) / f
                zf = z * cp_ + yc * sp_
                wx = cam[0] + xc * cy_ + zf * sy_
                wz = cam[2] - xc * sy_ + zf * cy_
                if (int(math.floor(wx * 2.0)) + int(math.floor(wz * 2.0))) % 2 == 0:
                    k *= 0.93
            for ch in range(3):
                val = colors[b, ch] * k
                rgb[r, q, ch] = 255 if val > 255.0 else np.uint8(val)
    # outline silhouettes (instance or depth discontinuities) so a person reads the shapes
    for r in range(height - 1):
        for q in range(width - 1):
            d0 = depth[r, q]
            edge = inst[r, q] != inst[r + 1, q] or inst[r, q] != inst[r, q + 1]
            if not edge:
                edge = abs(d0 - depth[r + 1, q]) > 0.08 * d0 or abs(d0 - depth[r, q + 1]) > 0.08 * d0
            if edge:
                for ch in range(3):
                    rgb[r, q, ch] = np.uint8(rgb[r, q, ch] * 0.62)


def _front_to_back(boxes: np.ndarray, cam: np.ndarray) -> np.ndarray:
    """Box order nearest first, so the depth test rejects most hidden pixels early."""
    lo = boxes[:, :3]
    hi = boxes[:, 3:]
    nearest = np.clip(cam.astype(np.float32), lo, hi)
    return np.argsort(((nearest - cam.astype(np.float32)) ** 2).sum(axis=1), kind="stable").astype(np.int64)


@dataclass
class Frame:
    rgb: np.ndarray
    depth: np.ndarray
    instance: np.ndarray


class BoxRenderer:
    """Renders :class:`SceneArrays` from a camera pose into preallocated buffers."""

    def __init__(self, width: int = 224, height: int = 224, hfov_deg: float = 90.0) -> None:
        if width < 8 or height < 8 or width > 2048 or height > 2048:
            raise ValueError(f"resolution {width}x{height} out of range 8..2048")
        self.width = width
        self.height = height
        self.f = (width / 2.0) / math.tan(math.radians(hfov_deg) / 2.0)
        self.cx = width / 2.0
        self.cy = height / 2.0

    def render(
        self, scene: SceneArrays, x: float, cam_y: float, z: float, yaw_deg: float, horizon_deg: float
    ) -> Frame:
        depth = np.empty((self.height, self.width), np.float32)
        inst = np.empty((self.height, self.width), np.int32)
        rgb = np.zeros((self.height, self.width, 3), np.uint8)
        prim = np.empty((self.height, self.width), np.int32)
        cam = np.array([x, cam_y, z], np.float64)
        _render_kernel(
            scene.boxes, scene.ids, scene.colors, scene.patterns, _FACE_SHADE, cam,
            math.radians(yaw_deg), math.radians(horizon_deg), self.width, self.height,
            self.f, self.cx, self.cy, depth, inst, rgb, prim, _front_to_back(scene.boxes, cam),
        )
        return Frame(rgb=rgb, depth=depth, instance=inst)


def backproject(
    depth: np.ndarray, rows: np.ndarray, cols: np.ndarray, f: float, cx: float, cy: float,
    x: float, cam_y: float, z: float, yaw_deg: float, horizon_deg: float,
) -> np.ndarray:
    """World points (N, 3) of the given pixels: the inverse of the renderer's projection."""
    d = depth[rows, cols].astype(np.float64)
    xc = d * (cols + 0.5 - cx) / f
    yc = -d * (rows + 0.5 - cy) / f
    p = math.radians(horizon_deg)
    yw = math.radians(yaw_deg)
    zf = d * math.cos(p) + yc * math.sin(p)
    dy = yc * math.cos(p) - d * math.sin(p)
    wx = x + xc * math.cos(yw) + zf * math.sin(yw)
    wz = z - xc * math.sin(yw) + zf * math.cos(yw)
    return np.stack([wx, cam_y + dy, wz], axis=1)
