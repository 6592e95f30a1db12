//! How the file sees its scene: the camera, the `[image]` settings, the lights.

use super::check::Check;
use super::context::Build;
use super::file::{self, SceneFile, Vec3Def};
use crate::camera::Camera;
use crate::light::{AreaLight, AreaShape, Light};
use crate::limits;
use crate::names::quote;
use crate::scene::error::SceneError;
use crate::scene::settings::{ImageField, Sampling};
use glam::{Vec3, Vec3A};
use std::ops::Range;

/// The camera of the file, checked.
pub(super) fn camera(def: &SceneFile, check: &Check) -> Result<Camera, SceneError> {
    let taken = def.gltf.iter().find_map(|g| g.use_camera.as_ref().filter(|u| *u.get_ref()));
    let Some(cam) = &def.camera else {
        if taken.is_some() {
            // A stand-in until the glTF file's camera is read.
            return Camera::look_at(Vec3A::Z, Vec3A::ZERO, Vec3A::Y, 40.0)
                .ok_or_else(|| check.err(0..0, "cannot set up a camera"));
        }
        return Err(check.err(0..0, "missing [camera] section (eye, look_at, fov)"));
    };
    if let Some(u) = taken {
        return Err(check.err(
            u.span(),
            "use_camera = true takes the glTF file's camera: the scene's [camera] must go (or set use_camera = false)",
        ));
    }
    let cam_span = cam.span();
    let cam = cam.get_ref();
    let eye = check.vec3(&cam.eye, "camera eye")?;
    let look_at = check.vec3(&cam.look_at, "camera look_at")?;
    let up = match &cam.up {
        Some(u) => check.direction(u, "camera up")?,
        None => Vec3A::Y,
    };
    if eye == look_at {
        return Err(check.err(cam.look_at.span(), "camera look_at must differ from eye"));
    }
    let hither = match &cam.hither {
        Some(h) => check.non_negative(h, "camera hither")?,
        None => 0.0,
    };
    let orthographic = match &cam.projection {
        None => false,
        Some(p) => match p.get_ref().as_str() {
            "perspective" => false,
            "orthographic" => true,
            other => {
                return Err(check.err(
                    p.span(),
                    format!(
                        "camera projection is \"perspective\" or \"orthographic\", not \"{}\"",
                        quote(other)
                    ),
                ))
            }
        },
    };
    let aperture = match &cam.aperture {
        Some(a) => check.non_negative(a, "camera aperture")?,
        None => 0.0,
    };
    if orthographic && aperture > 0.0 {
        let span = cam.aperture.as_ref().map_or(cam_span.clone(), |a| a.span());
        return Err(
            check.err(span, "a thin lens (aperture > 0) needs a perspective camera, not an orthographic one")
        );
    }
    let focus = match &cam.focus_distance {
        Some(f) => {
            let v = check.finite(f, "camera focus_distance")?;
            if v <= 0.0 {
                return Err(check.err(f.span(), format!("camera focus_distance must be positive, not {v}")));
            }
            v
        }
        None => (look_at - eye).length(),
    };
    let lens = (aperture > 0.0).then_some(crate::camera::Lens { radius: aperture, focus });
    let parallel_up = || {
        let span = cam.up.as_ref().map_or(cam_span.clone(), |u| u.span());
        check.err(span, "camera up must not be parallel to the view direction")
    };
    if orthographic {
        let height = ortho_height(cam, cam_span.clone(), check)?;
        let camera = Camera::orthographic(eye, look_at, up, height).map(|mut c| {
            c.hither = hither;
            c
        });
        return camera.ok_or_else(parallel_up);
    }
    if let Some(h) = &cam.ortho_height {
        return Err(check.err(h.span(), "ortho_height is for projection = \"orthographic\""));
    }
    let (key, fov) = match (&cam.fov, &cam.angle) {
        (Some(f), None) => ("fov", f),
        (None, Some(a)) => ("angle", a),
        (Some(_), Some(a)) => return Err(check.err(a.span(), "camera takes fov or angle, not both")),
        (None, None) => return Err(check.err(cam_span, "camera needs fov (vertical field of view, degrees)")),
    };
    let deg = check.finite(fov, &format!("camera {key}"))?;
    if !(deg > 0.0 && deg < 180.0) {
        return Err(check.err(
            fov.span(),
            format!("camera {key} must be between 0 and 180 degrees (exclusive), not {deg}"),
        ));
    }
    let camera = if key == "fov" {
        Camera::look_at(eye, look_at, up, deg).map(|mut c| {
            c.hither = hither;
            c
        })
    } else {
        Camera::nff(eye, look_at, up, deg, hither)
    };
    let camera = camera.map(|mut c| {
        c.lens = lens;
        c
    });
    camera.ok_or_else(parallel_up)
}

/// An orthographic camera's `ortho_height`, checked: given, finite, positive, and no `fov` or
/// `angle` beside it.
fn ortho_height(
    cam: &file::CameraDef,
    cam_span: std::ops::Range<usize>,
    check: &Check,
) -> Result<f32, SceneError> {
    if let Some(f) = cam.fov.as_ref().or(cam.angle.as_ref()) {
        return Err(check.err(f.span(), "an orthographic camera takes ortho_height, not fov or angle"));
    }
    let Some(h) = &cam.ortho_height else {
        return Err(
            check.err(cam_span, "an orthographic camera needs ortho_height (the height the image spans)")
        );
    };
    let height = check.finite(h, "camera ortho_height")?;
    if height <= 0.0 {
        return Err(check.err(h.span(), format!("camera ortho_height must be positive, not {height}")));
    }
    Ok(height)
}

/// The `[image]` table onto the builder's settings, checked.
pub(super) fn image(img: &file::ImageDef, t: &mut Build) -> Result<(), SceneError> {
    let (check, b) = (&t.check, &mut t.b);
    b.sampling_given(img.sampling.is_some());
    if let Some(bg) = &img.background {
        b.set_background(check.rgb_def(bg, "image background")?);
    }
    let mut capped = None;
    let s = b.settings_mut();
    if let Some(w) = &img.width {
        s.width = *w.get_ref();
    }
    if let Some(h) = &img.height {
        s.height = *h.get_ref();
    }
    if let Some(n) = &img.samples {
        s.samples = *n.get_ref();
    }
    s.sampling = match &img.sampling {
        None => Sampling::for_samples(s.samples),
        Some(m) => Sampling::parse(m.get_ref()).map_err(|e| check.err(m.span(), e))?,
    };
    if let Some(t) = &img.threshold {
        s.adaptive.threshold = check.finite(t, "image threshold")?;
    }
    if let Some(d) = &img.adaptive_depth {
        s.adaptive.depth = *d.get_ref();
    }
    if let Some(d) = &img.max_depth {
        s.max_depth = *d.get_ref();
        if let Some(w) = s.cap_depth() {
            let (line, col) = check.src.line_col(d.span().start);
            capped = Some(format!("{}:{line}:{col}: {w}", check.src.file));
        }
    }
    if let Some(list) = &img.aov {
        for name in list.get_ref() {
            s.layers.add_name(name).map_err(|e| check.err(list.span(), e))?;
        }
    }
    let valid = s.validate();
    if let Some(w) = capped {
        b.warn(w);
    }
    if let Err((field, msg)) = valid {
        let span = match field {
            ImageField::Width => img.width.as_ref().map(|v| v.span()),
            ImageField::Height => img.height.as_ref().map(|v| v.span()),
            ImageField::Samples => {
                img.samples.as_ref().map(|v| v.span()).or(img.sampling.as_ref().map(|v| v.span()))
            }
            ImageField::Threshold => img.threshold.as_ref().map(|v| v.span()),
            ImageField::AdaptiveDepth => img.adaptive_depth.as_ref().map(|v| v.span()),
        };
        return Err(check.err(span.unwrap_or(0..0), msg));
    }
    Ok(())
}

/// A light's `attenuation` (kc, kl, kq), checked: `[1, 0, 0]` when not given.
fn attenuation(check: &Check, a: &Option<Vec3Def>, what: &str) -> Result<(f32, f32, f32), SceneError> {
    match a {
        Some(a) => {
            let v = check.rgb_def(a, &format!("{what} attenuation"))?;
            if v == Vec3::ZERO {
                return Err(
                    check.err(a.span(), format!("{what} attenuation must not be all zero (d' would be 0)"))
                );
            }
            Ok((v.x, v.y, v.z))
        }
        None => Ok((1.0, 0.0, 0.0)),
    }
}

/// Lights in file order by kind: point lights, then directional lights, then spot lights.
pub(super) fn lights(def: &SceneFile, t: &mut Build) {
    t.each(&def.point_light, |t, l| {
        let position = t.check.vec3(&l.position, "point_light position")?;
        let intensity = t.check.rgb_def(&l.intensity, "point_light intensity")?;
        let (kc, kl, kq) = attenuation(&t.check, &l.attenuation, "point_light")?;
        t.b.add_light(Light::Point { position, intensity, kc, kl, kq });
        Ok(())
    });
    t.each(&def.directional_light, |t, l| {
        let direction = t.check.direction(&l.direction, "directional_light direction")?;
        let intensity = t.check.rgb_def(&l.intensity, "directional_light intensity")?;
        t.b.add_light(Light::Directional { direction, intensity });
        Ok(())
    });
    t.each(&def.spot_light, |t, l| {
        let check = &t.check;
        let position = check.vec3(&l.position, "spot_light position")?;
        let direction = check.direction(&l.direction, "spot_light direction")?;
        let cutoff = check.finite(&l.cutoff, "spot_light cutoff")?;
        if !(cutoff > 0.0 && cutoff <= 90.0) {
            return Err(check.err(
                l.cutoff.span(),
                format!("spot_light cutoff is a half-angle in (0, 90] degrees, not {cutoff}"),
            ));
        }
        let exponent = match &l.exponent {
            Some(e) => check.non_negative(e, "spot_light exponent")?,
            None => 0.0,
        };
        let intensity = check.rgb_def(&l.intensity, "spot_light intensity")?;
        let (kc, kl, kq) = attenuation(check, &l.attenuation, "spot_light")?;
        let cos_cutoff = cutoff.to_radians().cos();
        t.b.add_light(Light::Spot {
            position,
            direction,
            cos_cutoff,
            exponent,
            cos_inner: None,
            intensity,
            kc,
            kl,
            kq,
        });
        Ok(())
    });
}

/// `[[area_light]]`s, in file order; they are numbered after every other light (glTF's too).
pub(super) fn area_lights(def: &SceneFile, t: &mut Build) {
    t.each(&def.area_light, |t, l| {
        let check = &t.check;
        let a = l.get_ref();
        let shape = area_shape(check, l.span(), a)?;
        let intensity = check.rgb_def(&a.intensity, "area_light intensity")?;
        let (kc, kl, kq) = attenuation(check, &a.attenuation, "area_light")?;
        let samples = match &a.samples {
            None => 16,
            Some(s) => {
                let n = *s.get_ref();
                if !(1..=limits::MAX_AREA_SAMPLES).contains(&n) {
                    return Err(check.err(
                        s.span(),
                        format!("area_light samples must be 1 to {}, not {n}", limits::MAX_AREA_SAMPLES),
                    ));
                }
                n
            }
        };
        t.b.add_light(Light::Area(AreaLight { shape, intensity, kc, kl, kq, samples }));
        Ok(())
    });
}

/// An area light's shape: `corner`, `edge1`, `edge2`, or `center`, `radius`, and not both.
fn area_shape(check: &Check, span: Range<usize>, a: &file::AreaLightDef) -> Result<AreaShape, SceneError> {
    match (&a.corner, &a.edge1, &a.edge2, &a.center, &a.radius) {
        (Some(c), Some(e1), Some(e2), None, None) => {
            let corner = check.vec3(c, "area_light corner")?;
            let edge1 = check.vec3(e1, "area_light edge1")?;
            let edge2 = check.vec3(e2, "area_light edge2")?;
            let area = edge1.cross(edge2).length();
            if !(area > 0.0 && area.is_finite()) {
                return Err(check.err(
                    e2.span(),
                    "area_light edge1 and edge2 must span a parallelogram (they are parallel or zero)",
                ));
            }
            Ok(AreaShape::Parallelogram { corner, edge1, edge2 })
        }
        (None, None, None, Some(c), Some(r)) => {
            let center = check.vec3(c, "area_light center")?;
            let radius = check.finite(r, "area_light radius")?;
            if radius <= 0.0 {
                return Err(check.err(r.span(), format!("area_light radius must be positive, not {radius}")));
            }
            Ok(AreaShape::Sphere { center, radius })
        }
        _ => {
            // Point at the first key of the other shape, or at the table where keys are missing.
            let mixed = a.corner.is_some() || a.edge1.is_some() || a.edge2.is_some();
            let at = match (mixed, &a.center, &a.radius) {
                (true, Some(c), _) => c.span(),
                (true, None, Some(r)) => r.span(),
                _ => span,
            };
            Err(check.err(
                at,
                "an area_light is either a parallelogram (corner, edge1 and edge2) or a sphere (center and radius)",
            ))
        }
    }
}
