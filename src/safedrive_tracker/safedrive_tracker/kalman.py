# SPDX-License-Identifier: Apache-2.0
"""The default tracker: a constant-velocity Kalman filter per track, global assignment.

State per track: [x, y, vx, vy], the position and velocity of the object's near face
(what ranging measures) relative to the ego car in the vehicle frame. Which face is
nearest changes as an object passes (its rear, then its side; for a car across the road
its long side, then its end): the measured point jumps by about half a length and half a
width while the object moves smoothly. Each association therefore also tries those
jumps, where the geometry allows one (both faces about equally far); a detection taken
with a jump first moves the track's position by it, so that the velocity never sees
the jump (a face-change aware update).

Motion: constant velocity plus white (piecewise constant) acceleration noise, which covers
both the object's and the ego car's accelerations. Each frame all tracks are predicted to
the new stamp, then detections are assigned to tracks by the Hungarian method on the
Mahalanobis distance (gated by a chi-square bound on the full innovation covariance,
class must match, box width as a cue), the filter is corrected, unmatched tracks coast,
unmatched detections start tentative tracks. Tracks the camera cannot see any more
(outside its field of view, beyond the ranging limit) are deleted at once. All timing is
by stamps: confirmation needs updates at distinct stamps spanning a time, deletion a time
without update.
"""
from collections import deque
from dataclasses import dataclass, field
import math

import numpy as np
from safedrive_common.kitti import CAMERA_TO_BUMPER_M
from safedrive_tracker.core import (
    class_size, is_upper_bound, measurement_noise, STATE_COASTING, STATE_CONFIRMED,
    STATE_TENTATIVE, TrackerBase, TrackEstimate)
from scipy.optimize import linear_sum_assignment
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

GATED = 1e9          # cost of a pair outside the gate
NO_INFORMATION_STD_M = 1e4   # longitudinal std of a cut-off bound consistent with the track
# A face change is possible where the new face is the nearer one now but was not much
# nearer a frame ago (the nearest face changes where both are equally far): it may be
# nearer by this plus the track's motion in one frame, or farther by this.
FACE_TOLERANCE_M = 0.5
JUMP_MIN_UPDATES = 3     # updates (2 differences) before a track's velocity is known
# A face changes once as an object passes; jumps in quick succession are motion the
# model has not followed, which must reach the velocity.
JUMP_MIN_INTERVAL_S = 1.0
WIDTH_STD_M = 0.1        # spread of a class's width (side-face offset)
WIDTH_CUE_STD_M = 0.3    # measured width difference that costs 1 (ranging's width jitter)
WIDTH_CUE_MAX = 9.0      # the width cue never adds more than 3 sigma
PAIRS_PER_CHUNK = 65536  # association cost in blocks of tracks: memory O(block), not O(N M)
DENSE_LIMIT = 250_000    # a gated cost matrix up to this size is solved in one piece


@dataclass
class _Book:
    """Per-track bookkeeping next to the filter arrays."""

    id: int
    class_name: str
    last_measurement: object
    first_update_s: float
    last_update_s: float
    updates: int = 1          # distinct stamps with an update
    age_frames: int = 0
    missed_frames: int = 0
    confirmed: bool = False
    last_jump_s: float = -math.inf   # stamp of the latest face change
    width_sum_m: float = 0.0  # measured widths (ranging's width_m), for the width cue
    width_count: int = 0
    # (normalised innovation squared, degrees of freedom) of the latest updates
    consistency: deque = field(default_factory=deque)

    nis_sum: float = 0.0      # sums over `consistency`, kept as it changes
    dof_sum: float = 0.0

    def add_consistency(self, nis_dof, window):
        """Add one update's (NIS, dof), keeping the latest `window`."""
        self.consistency.append(nis_dof)
        self.nis_sum += nis_dof[0]
        self.dof_sum += nis_dof[1]
        while len(self.consistency) > window:
            nis, dof = self.consistency.popleft()
            self.nis_sum -= nis
            self.dof_sum -= dof

    def velocity_std_scale(self):
        """sqrt(mean NIS / mean dof) over the latest updates, at least 1."""
        if self.dof_sum <= 0.5:        # none (a satisfied bound counts 1 dof)
            return 1.0
        return math.sqrt(max(self.nis_sum / self.dof_sum, 1.0))

    def add_width(self, width_m):
        if math.isfinite(width_m) and width_m > 0.0:
            self.width_sum_m += width_m
            self.width_count += 1

    @property
    def measured_width_m(self):
        return self.width_sum_m / self.width_count if self.width_count else math.nan


class KalmanTracker(TrackerBase):

    field_of_view = None      # safedrive_common.field_of_view.FieldOfView, or None
    _dt_s = 0.0               # time step of the latest new stamp [s]

    def set_field_of_view(self, field_of_view):
        """Tracks predicted outside this view (and unmatched) are deleted; None: no limit."""
        self.field_of_view = field_of_view

    def _clear(self):
        self._x = np.zeros((0, 4))
        self._size = np.zeros((0, 3))      # per track: class length, width, length std [m]
        self._P = np.zeros((0, 4, 4))
        self._books = []

    def _step(self, dt, stamp_s, measurements, ego_speed_mps, new_stamp):
        if new_stamp:
            self._predict(dt)
            self._dt_s = dt
        self._stamp_s = stamp_s
        z = np.array([[m.longitudinal_m, m.lateral_m] for m in measurements]).reshape(-1, 2)
        camera_xy = ((self.field_of_view.camera_x_m, self.field_of_view.camera_y_m)
                     if self.field_of_view is not None else (-CAMERA_TO_BUMPER_M, 0.0))
        std, cov_xy = measurement_noise(self.config, measurements, camera_xy)
        bound = np.array([is_upper_bound(m) for m in measurements], dtype=bool)
        width = np.array([m.width_m for m in measurements], float)
        classes = [m.class_name for m in measurements]
        cue = (z, std, cov_xy, bound, width, classes)
        pairs = self._associate(cue, self.config.gate_chi2)
        pairs += self._second_chance(pairs, cue)
        # A detection of a track already updated at this stamp (the same frame sent
        # again) is the same observation: no second update, no new track.
        repeated = {m for t, m, _ in pairs if self._books[t].last_update_s == stamp_s}
        pairs = [p for p in pairs if p[1] not in repeated]
        consistency = self._correct(pairs, z, std, cov_xy, bound)
        updated = {t: (m, face) for t, m, face in pairs}
        for index, book in enumerate(self._books):
            if index in updated:
                m, jump = updated[index]
                if jump:
                    book.last_jump_s = stamp_s
                book.missed_frames = 0
                book.updates += 1
                book.last_update_s = stamp_s
                book.last_measurement = measurements[m]
                book.add_width(width[m])
                book.add_consistency(consistency[index],
                                     self.config.consistency_window_updates)
                book.confirmed |= self._confirmable(book)
            elif new_stamp:
                book.missed_frames += 1
        self._delete_lost(stamp_s, set(updated))
        matched = {m for _, m, _ in pairs} | repeated
        for index, measurement in enumerate(measurements):
            if index not in matched:
                self._birth(measurement, z[index], std[index], stamp_s)
        return self._estimates(ego_speed_mps)

    def _confirmable(self, book):
        return (book.updates >= self.config.confirmation_updates
                and book.last_update_s - book.first_update_s
                >= self.config.confirmation_time_s)

    # Filter steps ------------------------------------------------------------------------

    def _predict(self, dt):
        for book in self._books:
            book.age_frames += 1
        if dt <= 0.0 or not self._books:
            return
        F = np.eye(4)
        F[0, 2] = F[1, 3] = dt
        # White acceleration per track: the configured x / y parts plus the ego's yaw
        # acceleration, which moves every point across its line of sight by range * alpha
        # (for u_perp = (-y, x) / r: alpha^2 [[y^2, -x y], [-x y, x^2]]).
        cfg = self.config
        x, y = self._x[:, 0], self._x[:, 1]
        alpha2 = cfg.yaw_acceleration_std_radps2 ** 2
        acc = np.zeros((len(x), 2, 2))
        acc[:, 0, 0] = cfg.acceleration_std_longitudinal_mps2 ** 2 + alpha2 * y * y
        acc[:, 1, 1] = cfg.acceleration_std_lateral_mps2 ** 2 + alpha2 * x * x
        acc[:, 0, 1] = acc[:, 1, 0] = -alpha2 * x * y
        q = np.array([[dt ** 4 / 4.0, dt ** 3 / 2.0], [dt ** 3 / 2.0, dt * dt]])
        Q = np.kron(acc, q)             # (T, 4, 4) in the order x, vx, y, vy
        order = [0, 2, 1, 3]            # -> x, y, vx, vy
        Q = Q[:, order][:, :, order]
        self._x = self._x @ F.T
        self._P = F @ self._P @ F.T + Q

    def _jumps(self, tracks):
        """Per track (T, 5): the near-face point jumps (no change, then end <-> side for an
        object along the road, long side <-> end for one across it) (T, 5, 2), their
        variance from the class size spread (T, 5, 2), and which are possible here."""
        point = self._x[tracks, :2]
        sizes = self._size[tracks]
        half_length, half_width, half_length_std = (sizes / 2.0).T
        # Towards the ego's centre line: a side face is the one facing us.
        s = np.where(point[:, 1] >= 0.0, 1.0, -1.0)
        jump = np.zeros((len(tracks), 5, 2))
        jump[:, 1] = np.column_stack([half_length, -s * half_width])    # end -> side
        jump[:, 2] = -jump[:, 1]                                         # side -> end
        jump[:, 3] = np.column_stack([half_width, -s * half_length])    # across: side -> end
        jump[:, 4] = -jump[:, 3]
        variance = np.zeros_like(jump)
        along = np.column_stack([half_length_std ** 2, np.full(len(tracks), WIDTH_STD_M ** 2)])
        variance[:, 1:3] = along[:, None, :]
        variance[:, 3:5] = along[:, None, ::-1]
        before = np.hypot(point[:, 0], point[:, 1])[:, None]
        after = np.hypot(*(point[:, None, :] + jump).transpose(2, 0, 1))
        moved = np.hypot(self._x[tracks, 2], self._x[tracks, 3])[:, None] * self._dt_s
        possible = ((after - before <= FACE_TOLERANCE_M)
                    & (before - after <= FACE_TOLERANCE_M + moved))
        possible[:, 0] = True
        return jump, variance, possible

    def _pair_costs(self, tracks, cue, meas, gate_chi2):
        """Gated pairs of `tracks` x `meas`, computed in blocks of tracks: arrays of
        track index, measurement index, face jump and cost."""
        z, std, cov_xy, bound, width, classes = cue
        found = []
        tracks, meas = np.asarray(tracks, int), np.asarray(meas, int)
        if len(tracks) == 0 or len(meas) == 0:
            return [np.zeros(0, int)] * 3 + [np.zeros(0)]
        zm, rm, bm, wm = z[meas], std[meas] ** 2, bound[meas], width[meas]
        cm_xy = cov_xy[meas]
        names = sorted(set(classes) | {b.class_name for b in self._books})
        code = {name: i for i, name in enumerate(names)}
        cm = np.array([code[classes[j]] for j in meas])
        books = self._books
        track_class = np.array([code[books[t].class_name] for t in tracks])
        track_width = np.array([books[t].measured_width_m for t in tracks])
        sizes = self._size[tracks]
        track_jump = np.hypot(sizes[:, 0], sizes[:, 1]) / 2.0      # longest face jump
        track_jump_var = (sizes[:, 2] / 2.0) ** 2 + WIDTH_STD_M ** 2
        # A face change explains a detection only where the track's own motion cannot
        # (no jump outside the gate) and that motion is known (a young track would
        # otherwise take its first movements for face changes).
        established = np.array([books[t].updates >= JUMP_MIN_UPDATES
                                and self._stamp_s - books[t].last_jump_s
                                >= JUMP_MIN_INTERVAL_S for t in tracks], dtype=bool)
        block = max(1, PAIRS_PER_CHUNK // len(meas))
        for start in range(0, len(tracks), block):
            part = slice(start, start + block)
            chunk = tracks[part]
            # The detection where the track's motion puts it (no face change).
            P = self._P[chunk]
            y = zm[None, :, :] - self._x[chunk, None, :2]                 # (C, M, 2)
            y[..., 0] = np.where(bm[None, :] & (y[..., 0] > 0.0), 0.0, y[..., 0])
            a = P[:, None, 0, 0] + rm[None, :, 0]
            d = P[:, None, 1, 1] + rm[None, :, 1]
            b = P[:, None, 0, 1] + cm_xy[None, :]
            mahalanobis, log_det = _mahalanobis(y, a, b, d)
            same = track_class[part, None] == cm[None, :]
            with np.errstate(invalid='ignore'):
                width_cost = np.nan_to_num(np.minimum(
                    ((wm[None, :] - track_width[part, None]) / WIDTH_CUE_STD_M) ** 2,
                    WIDTH_CUE_MAX), nan=0.0)
            # + log det S: of two tracks equally far in sigmas, the sharper one is likelier.
            cost = np.where(same & (mahalanobis <= gate_chi2),
                            mahalanobis + log_det + width_cost, np.inf)
            face = np.zeros(cost.shape, int)
            # Face changes only for an established track that no detection of its class
            # fits without one, and only towards detections within a face jump plus the
            # gate of it.
            lost = established[part] & ~np.isfinite(cost).any(axis=1)
            rows, cols = np.nonzero(same & lost[:, None])
            if len(rows):
                reach = (track_jump[part][rows] + np.sqrt(gate_chi2 * (
                    a[rows, cols] + d[rows, cols] + track_jump_var[part][rows])))
                near = y[rows, cols, 0] ** 2 + y[rows, cols, 1] ** 2 <= reach ** 2
                rows, cols = rows[near], cols[near]
            if len(rows):
                jump, jump_var, possible = self._jumps(chunk[rows])        # (K, 5, ...)
                yj = zm[cols, None, :] - (self._x[chunk[rows], None, :2] + jump)
                yj[..., 0] = np.where(bm[cols, None] & (yj[..., 0] > 0.0), 0.0, yj[..., 0])
                aj = a[rows, cols, None] + jump_var[..., 0]
                dj = d[rows, cols, None] + jump_var[..., 1]
                mj, log_det_j = _mahalanobis(yj, aj, b[rows, cols, None], dj)
                cj = np.where(possible & (mj <= gate_chi2),
                              mj + log_det_j + self.config.face_change_cost, np.inf)
                cj[:, 0] = np.inf
                best_jump = np.argmin(cj, axis=1)
                cost[rows, cols] = cj[np.arange(len(rows)), best_jump] + width_cost[rows, cols]
                face[rows, cols] = best_jump
            rows, cols = np.nonzero(np.isfinite(cost))
            found.append((chunk[rows], meas[cols], face[rows, cols], cost[rows, cols]))
        return [np.concatenate(column) for column in zip(*found)]

    def _associate(self, cue, gate_chi2, tracks=None, meas=None):
        """(track, measurement, jump) triples: Hungarian on the gated cost. A large problem
        is split into connected groups of tracks and detections, so that no cost matrix
        spans all N x M."""
        tracks = np.arange(len(self._books)) if tracks is None else tracks
        meas = np.arange(len(cue[0])) if meas is None else meas
        t_index, m_index, face, cost = self._pair_costs(tracks, cue, meas, gate_chi2)
        if len(cost) == 0:
            return []
        tracks, meas = np.asarray(tracks, int), np.asarray(meas, int)
        if len(tracks) * len(meas) <= DENSE_LIMIT:
            # Small: one matrix over the tracks and detections taking part (both sorted).
            groups = [(tracks, meas, np.searchsorted(tracks, t_index),
                       np.searchsorted(meas, m_index), slice(None))]
        else:
            track_nodes, t_pos = np.unique(t_index, return_inverse=True)
            meas_nodes, m_pos = np.unique(m_index, return_inverse=True)
            size = len(track_nodes) + len(meas_nodes)
            graph = coo_matrix((np.ones(len(cost)), (t_pos, m_pos + len(track_nodes))),
                               shape=(size, size))
            _, label = connected_components(graph, directed=False)
            groups = []
            for group in np.unique(label[t_pos]):
                edges = label[t_pos] == group
                g_tracks, g_t = np.unique(t_index[edges], return_inverse=True)
                g_meas, g_m = np.unique(m_index[edges], return_inverse=True)
                groups.append((g_tracks, g_meas, g_t, g_m, edges))
        pairs = []
        for g_tracks, g_meas, g_t, g_m, edges in groups:
            matrix = np.full((len(g_tracks), len(g_meas)), GATED)
            faces = np.zeros(matrix.shape, int)
            matrix[g_t, g_m], faces[g_t, g_m] = cost[edges], face[edges]
            rows, cols = linear_sum_assignment(matrix)
            keep = matrix[rows, cols] < GATED
            pairs += list(zip(g_tracks[rows[keep]].tolist(), g_meas[cols[keep]].tolist(),
                              faces[rows[keep], cols[keep]].tolist()))
        return pairs

    def _second_chance(self, pairs, cue):
        """Confirmed tracks left without a detection may take a leftover one in a wider gate.

        A detector outlier (a box a few pixels off for one frame) can pull a track so that
        the next, good detection falls just outside the gate; it would then start a
        duplicate track next to the coasting one. Leftovers only: no pair from the first
        round changes.
        """
        taken_tracks = {t for t, _, _ in pairs}
        taken_meas = {m for _, m, _ in pairs}
        tracks = [i for i, book in enumerate(self._books)
                  if book.confirmed and i not in taken_tracks]
        meas = [j for j in range(len(cue[0])) if j not in taken_meas]
        if not tracks or not meas:
            return []
        return self._associate(cue, self.config.second_chance_gate_chi2, tracks, meas)

    def _correct(self, pairs, z, std, cov_xy, bound):
        """Kalman update of the paired tracks; {track: (NIS, dof)} of their innovations."""
        if not pairs:
            return {}
        tracks = np.array([t for t, _, _ in pairs])
        meas = np.array([m for _, m, _ in pairs])
        jumps = np.array([f for _, _, f in pairs])
        changed = np.nonzero(jumps)[0]
        if len(changed):
            # The visible face changed: the track moves with it, its velocity stays.
            jump, jump_var, _ = self._jumps(tracks[changed])
            rows, moved = np.arange(len(changed)), tracks[changed]
            self._x[moved, :2] += jump[rows, jumps[changed]]
            self._P[moved, 0, 0] += jump_var[rows, jumps[changed], 0]
            self._P[moved, 1, 1] += jump_var[rows, jumps[changed], 1]
        y = z[meas] - self._x[tracks, :2]
        y[:, 0] = np.where(bound[meas] & (y[:, 0] > 0.0), 0.0, y[:, 0])
        variance = std[meas] ** 2
        # A cut-off range that the track already satisfies says nothing about distance.
        consistent_bound = bound[meas] & (y[:, 0] == 0.0)
        variance[consistent_bound, 0] = NO_INFORMATION_STD_M ** 2
        R = np.zeros((len(tracks), 2, 2))
        R[:, 0, 0], R[:, 1, 1] = variance[:, 0], variance[:, 1]
        R[:, 0, 1] = R[:, 1, 0] = np.where(consistent_bound, 0.0, cov_xy[meas])
        P = self._P[tracks]
        PHt = P[:, :, :2]                                   # P H^T, H = [I 0]
        S = P[:, :2, :2] + R
        S_inv = np.linalg.inv(S)
        K = PHt @ S_inv                                     # (K, 4, 2)
        nis = np.einsum('ki,kij,kj->k', y, S_inv, y)
        dof = np.where(consistent_bound, 1.0, 2.0)          # a satisfied bound: lateral only
        self._x[tracks] += (K @ y[:, :, None])[:, :, 0]
        # P - K S K^T (K is the optimal gain, so this equals the Joseph form), kept
        # exactly symmetric.
        P = P - K @ S @ K.transpose(0, 2, 1)
        self._P[tracks] = 0.5 * (P + P.transpose(0, 2, 1))
        return dict(zip(tracks.tolist(), zip(nis.tolist(), dof.tolist())))

    def _delete_lost(self, stamp_s, updated):
        """Delete tracks unseen for too long, and unmatched ones the camera cannot see."""
        if not self._books:
            return
        cfg = self.config
        unseen_s = np.array([stamp_s - b.last_update_s for b in self._books])
        limit_s = np.array([cfg.max_coast_s if b.confirmed else cfg.tentative_max_coast_s
                            for b in self._books])
        # A small epsilon: 8 frames of a 0.1 s stream must not hinge on float rounding.
        keep = unseen_s <= limit_s + 1e-6
        points = self._x[:, :2]
        seen = np.array([i in updated for i in range(len(self._books))])
        keep &= seen | (points[:, 0] <= cfg.max_range_m)
        if self.field_of_view is not None:
            # Margin: half the class width, so a truncated object whose near-face centre
            # has just left the image still counts as in view.
            margin = self._size[:, 1] / 2.0
            keep &= seen | self.field_of_view.contains(points[:, 0], points[:, 1], margin)
        if np.all(keep):
            return
        self._x, self._P, self._size = self._x[keep], self._P[keep], self._size[keep]
        self._books = [book for book, k in zip(self._books, keep) if k]

    def _birth(self, measurement, z, std, stamp_s):
        cfg = self.config
        state = np.array([z[0], z[1], 0.0, 0.0])
        variances = [std[0] ** 2, std[1] ** 2, cfg.initial_velocity_std_longitudinal_mps ** 2,
                     cfg.initial_velocity_std_lateral_mps ** 2]
        if is_upper_bound(measurement):
            variances[0] = (z[0] / 2.0) ** 2    # somewhere between the bumper and the bound
        self._x = np.vstack([self._x, state])
        self._size = np.vstack([self._size, class_size(measurement.class_name)])
        self._P = np.concatenate([self._P, np.diag(variances)[None]])
        book = _Book(id=self._new_id(), class_name=measurement.class_name,
                     last_measurement=measurement, first_update_s=stamp_s,
                     last_update_s=stamp_s)
        book.add_width(measurement.width_m)
        book.confirmed = self._confirmable(book)
        self._books.append(book)

    # Output ------------------------------------------------------------------------------

    def _estimates(self, ego_speed_mps):
        if not self._books:
            return []
        P = self._P
        a, b, d = P[:, 0, 0], P[:, 0, 1], P[:, 1, 1]
        largest = 0.5 * (a + d) + np.sqrt(0.25 * (a - d) ** 2 + b * b)
        # The filter's velocity std holds only as far as its noise model does. Where the
        # latest innovations are larger than the model expects (real box jitter; a young
        # track that took detections of neighbouring parked cars in turn, seen on KITTI
        # 0052), the reported std grows by sqrt(mean NIS / dof), so that consumers do not
        # trust a velocity the data contradict. The filter itself is not changed.
        scale = np.array([b.velocity_std_scale() for b in self._books])
        velocity_scale = np.concatenate([np.ones((len(scale), 2)),
                                         np.repeat(scale[:, None], 2, axis=1)], axis=1)
        covariance = P * velocity_scale[:, :, None] * velocity_scale[:, None, :]
        # Plain Python numbers in one go (numpy scalars one by one cost more than the rest).
        state = self._x.tolist()
        stds = np.sqrt(np.column_stack([largest, covariance[:, 2, 2], covariance[:, 3, 3],
                                        a, d])).tolist()
        flat = covariance.reshape(len(covariance), 16).tolist()
        widths = np.where(self._measured_widths() > 0.0, self._measured_widths(),
                          self._size[:, 1]).tolist()
        lengths = self._size[:, 0].tolist()
        ego_known = ego_speed_mps is not None
        estimates = []
        for i, book in enumerate(self._books):
            x, y, vx, vy = state[i]
            if not book.confirmed:
                status = STATE_TENTATIVE
            else:
                status = STATE_CONFIRMED if book.missed_frames == 0 else STATE_COASTING
            position_std, vx_std, vy_std, x_std, y_std = stds[i]
            estimates.append(TrackEstimate(
                id=book.id, class_name=book.class_name, state=status,
                longitudinal_m=x, lateral_m=y,
                velocity_longitudinal_mps=vx, velocity_lateral_mps=vy,
                position_std_m=position_std,
                velocity_longitudinal_std_mps=vx_std, velocity_lateral_std_mps=vy_std,
                absolute_velocity_valid=ego_known,
                absolute_velocity_longitudinal_mps=vx + ego_speed_mps if ego_known else 0.0,
                absolute_velocity_lateral_mps=vy if ego_known else 0.0,
                age_frames=book.age_frames, missed_frames=book.missed_frames,
                last_measurement=book.last_measurement,
                longitudinal_std_m=x_std, lateral_std_m=y_std, covariance=tuple(flat[i]),
                length_m=lengths[i], width_m=widths[i]))
        return estimates

    def _measured_widths(self):
        """(T,) mean measured width per track; NaN where none was measured."""
        return np.array([b.measured_width_m for b in self._books], float)


def _mahalanobis(y, a, b, d):
    """y^T S^-1 y and log det S for S = [[a, b], [b, d]] (arrays broadcasting with y[..., 0])."""
    det = a * d - b * b
    return (d * y[..., 0] ** 2 - 2.0 * b * y[..., 0] * y[..., 1]
            + a * y[..., 1] ** 2) / det, np.log(det)
