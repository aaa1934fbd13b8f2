//! The viewport camera: orbit, pan and zoom about a target for 3-D, a flat view down the z
//! axis for plane strain; projection, the ray under a cursor and picking the particle on it.

use glam::{Mat4, Vec2, Vec3};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrbitCamera {
    /// Point looked at (display space, m).
    pub target: Vec3,
    /// Distance from the target (m); in the flat view it sets the visible height.
    pub distance: f32,
    /// Rotation about the vertical (y) axis (rad).
    pub yaw: f32,
    /// Elevation above the x-z plane (rad).
    pub pitch: f32,
    /// Plane strain: look down -z with x to the right and y up, no orbit.
    pub flat: bool,
    /// Vertical field of view (rad).
    pub fov_y: f32,
}

impl OrbitCamera {
    /// A camera that shows the box `lo..hi` whole.
    pub fn fit(lo: Vec3, hi: Vec3, flat: bool, aspect: f32) -> Self {
        let fov_y = 35f32.to_radians();
        let half = 0.5 * (hi - lo);
        let radius = if flat {
            half.y.max(half.x / aspect.max(1e-3))
        } else {
            half.length()
        }
        .max(1e-9);
        let distance = 1.15 * radius / (0.5 * fov_y).tan();
        OrbitCamera {
            target: 0.5 * (lo + hi),
            distance,
            yaw: if flat { 0.0 } else { -0.6 },
            pitch: if flat { 0.0 } else { 0.45 },
            flat,
            fov_y,
        }
    }

    /// Unit vector from the target to the eye.
    fn back(&self) -> Vec3 {
        if self.flat {
            return Vec3::Z;
        }
        Vec3::new(
            self.pitch.cos() * self.yaw.sin(),
            self.pitch.sin(),
            self.pitch.cos() * self.yaw.cos(),
        )
    }

    pub fn eye(&self) -> Vec3 {
        self.target + self.distance * self.back()
    }

    /// Camera right and up vectors in display space.
    pub fn basis(&self) -> (Vec3, Vec3) {
        let back = self.back();
        let right = Vec3::Y.cross(back).normalize_or(Vec3::X);
        (right, back.cross(right))
    }

    pub fn view(&self) -> Mat4 {
        let (_, up) = self.basis();
        Mat4::look_at_rh(self.eye(), self.target, up)
    }

    /// Metres per pixel at the target's depth in a viewport `height` pixels high.
    pub fn metres_per_pixel(&self, height: f32) -> f32 {
        2.0 * self.half_height() / height.max(1.0)
    }

    /// Half the visible height at the target (m).
    fn half_height(&self) -> f32 {
        self.distance * (0.5 * self.fov_y).tan()
    }

    pub fn projection(&self, aspect: f32) -> Mat4 {
        let near = (self.distance * 1e-3).max(1e-12);
        let far = self.distance * 20.0;
        if self.flat {
            let h = self.half_height();
            Mat4::orthographic_rh(-h * aspect, h * aspect, -h, h, near, far)
        } else {
            Mat4::perspective_rh(self.fov_y, aspect, near, far)
        }
    }

    pub fn view_projection(&self, aspect: f32) -> Mat4 {
        self.projection(aspect) * self.view()
    }

    /// Turn by a drag of (dx, dy) pixels; the flat view does not turn.
    pub fn orbit(&mut self, dx: f32, dy: f32) {
        if self.flat {
            return;
        }
        self.yaw -= dx * 0.008;
        self.pitch = (self.pitch + dy * 0.008).clamp(-1.5, 1.5);
    }

    /// Move the target with a drag of (dx, dy) pixels in a viewport `height` pixels high.
    pub fn pan(&mut self, dx: f32, dy: f32, height: f32) {
        let (right, up) = self.basis();
        let per_px = 2.0 * self.half_height() / height.max(1.0);
        self.target += (-dx * right + dy * up) * per_px;
    }

    /// Zoom by `factor` (> 1 moves closer).
    pub fn zoom(&mut self, factor: f32) {
        if factor.is_finite() && factor > 0.0 {
            self.distance = (self.distance / factor).max(1e-12);
        }
    }

    /// Look from a named direction (3-D; the flat view keeps looking down -z): "front" from +z
    /// (the cut's plane), "side" from +x, "top" from +y, "iso" the fitted view's angle.
    pub fn preset(&mut self, name: &str) {
        if self.flat {
            return;
        }
        let (yaw, pitch) = match name {
            "front" => (0.0, 0.0),
            "side" => (std::f32::consts::FRAC_PI_2, 0.0),
            "top" => (0.0, 1.5),
            _ => (-0.6, 0.45),
        };
        self.yaw = yaw;
        self.pitch = pitch;
    }

    /// Zoom by `factor` toward the point under the cursor at `ndc` (-1..1, y up) in the
    /// target's plane: that point stays under the cursor.
    pub fn zoom_at(&mut self, factor: f32, ndc: Vec2, aspect: f32) {
        if !(factor.is_finite() && factor > 0.0) {
            return;
        }
        let (right, up) = self.basis();
        let h = self.half_height();
        let offset = ndc.x * h * aspect * right + ndc.y * h * up;
        self.zoom(factor);
        let kept = self.half_height() / h;
        self.target += offset * (1.0 - kept);
    }

    /// The ray under normalised device coordinates `ndc` (-1..1, y up): origin and direction.
    pub fn ray(&self, ndc: Vec2, aspect: f32) -> (Vec3, Vec3) {
        let inv = self.view_projection(aspect).inverse();
        let a = inv.project_point3(ndc.extend(0.0));
        let b = inv.project_point3(ndc.extend(1.0));
        (a, (b - a).normalize_or(-self.back()))
    }

    /// Where `p` lands in normalised device coordinates.
    pub fn project(&self, p: Vec3, aspect: f32) -> Vec3 {
        self.view_projection(aspect).project_point3(p)
    }
}

/// The point nearest the eye among those within `radius` of the ray (`points` in display
/// space).
pub fn pick(points: &[[f32; 3]], ray: (Vec3, Vec3), radius: f32) -> Option<usize> {
    let (o, d) = ray;
    let mut best: Option<(usize, f32)> = None;
    for (k, p) in points.iter().enumerate() {
        let v = Vec3::from_array(*p) - o;
        let t = v.dot(d);
        if t < 0.0 || !t.is_finite() {
            continue;
        }
        if (v - t * d).length_squared() <= radius * radius && best.is_none_or(|(_, bt)| t < bt) {
            best = Some((k, t));
        }
    }
    best.map(|b| b.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_fitted_camera_sees_the_box_and_a_click_picks_what_it_shows() {
        for flat in [true, false] {
            let (lo, hi) = (Vec3::ZERO, Vec3::new(24e-6, 9.6e-6, 4e-6));
            let cam = OrbitCamera::fit(lo, hi, flat, 16.0 / 9.0);
            for corner in [lo, hi, Vec3::new(hi.x, lo.y, hi.z)] {
                let ndc = cam.project(corner, 16.0 / 9.0);
                assert!(
                    ndc.x.abs() <= 1.0 && ndc.y.abs() <= 1.0 && (0.0..=1.0).contains(&ndc.z),
                    "flat {flat}: {corner} at {ndc}"
                );
            }
            // Clicking where a point is drawn picks it, not its neighbours.
            let points: Vec<[f32; 3]> = (0..50).map(|k| [k as f32 * 0.5e-6, 5e-6, 2e-6]).collect();
            let target = Vec3::from_array(points[17]);
            let ndc = cam.project(target, 16.0 / 9.0).truncate();
            let ray = cam.ray(ndc, 16.0 / 9.0);
            assert_eq!(pick(&points, ray, 0.2e-6), Some(17), "flat {flat}");
        }
    }

    #[test]
    fn zooming_at_the_cursor_keeps_the_point_under_it() {
        for flat in [true, false] {
            let mut c = OrbitCamera::fit(Vec3::ZERO, Vec3::new(4.0, 2.0, 1.0), flat, 1.6);
            let ndc = Vec2::new(0.6, -0.4);
            // The point of the target's plane under the cursor.
            let (right, up) = c.basis();
            let h = c.half_height();
            let p = c.target + ndc.x * h * 1.6 * right + ndc.y * h * up;
            assert!((c.project(p, 1.6).truncate() - ndc).length() < 1e-4);
            c.zoom_at(2.5, ndc, 1.6);
            let after = c.project(p, 1.6).truncate();
            assert!((after - ndc).length() < 1e-4, "flat {flat}: {after:?}");
            // A plain zoom moves it away from the cursor.
            let mut d = OrbitCamera::fit(Vec3::ZERO, Vec3::new(4.0, 2.0, 1.0), flat, 1.6);
            d.zoom(2.5);
            assert!((d.project(p, 1.6).truncate() - ndc).length() > 0.1);
        }
    }

    #[test]
    fn presets_look_along_the_axes() {
        let mut c = OrbitCamera::fit(Vec3::ZERO, Vec3::ONE, false, 1.0);
        for (name, back) in [("front", Vec3::Z), ("side", Vec3::X)] {
            c.preset(name);
            let eye = (c.eye() - c.target).normalize();
            assert!((eye - back).length() < 1e-5, "{name}: {eye:?}");
        }
        c.preset("top");
        assert!((c.eye() - c.target).normalize().y > 0.99);
        let mut flat = OrbitCamera::fit(Vec3::ZERO, Vec3::ONE, true, 1.0);
        let before = flat;
        flat.preset("side");
        assert_eq!(flat, before, "the plane-strain view does not turn");
    }

    #[test]
    fn pan_and_zoom_move_the_view_and_the_flat_view_does_not_orbit() {
        let mut cam = OrbitCamera::fit(Vec3::ZERO, Vec3::ONE, true, 1.0);
        let before = cam;
        cam.orbit(100.0, 50.0);
        assert_eq!(cam, before);
        cam.pan(100.0, 0.0, 100.0);
        assert!(
            cam.target.x < before.target.x,
            "dragging right moves the view left"
        );
        cam.zoom(2.0);
        assert!((cam.distance - before.distance / 2.0).abs() < 1e-6);
        let mut orbit = OrbitCamera::fit(Vec3::ZERO, Vec3::ONE, false, 1.0);
        orbit.orbit(100.0, 0.0);
        assert!(orbit.yaw != OrbitCamera::fit(Vec3::ZERO, Vec3::ONE, false, 1.0).yaw);
    }
}
