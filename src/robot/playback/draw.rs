//! The robot drawn with [`crate::util::raster`]'s canvas (tiny-skia): front and side views of the standing kinematic model on its
//! floor, with the title and the time.

use crate::robot::kinematics::{Landmark, LinkPoses, Pose, Vec3, forward_kinematics};
use crate::robot::model::{Angles, link_index};
use crate::util::raster::{self, Canvas, Rgb};
use crate::util::text;
use crate::{Error, Result};
use ab_glyph::FontRef;
use tiny_skia::{Pixmap, Transform};

const BACKGROUND: Rgb = [236, 240, 244];
const FLOOR: Rgb = [196, 202, 210];
const FLOOR_EDGE: Rgb = [150, 158, 170];
const TORSO: Rgb = [222, 226, 232];
const TRIM: Rgb = [70, 78, 92];
const LEFT: Rgb = [52, 116, 214];
const RIGHT: Rgb = [228, 118, 40];
const JOINT_DOT: Rgb = [40, 44, 52];
const TEXT: Rgb = [30, 34, 40];
const VISOR: Rgb = [40, 48, 64];

fn shade(c: Rgb, f: f32) -> Rgb {
    c.map(|v| (v as f32 * f).clamp(0.0, 255.0) as u8)
}

/// Something to draw, in world coordinates, sorted back to front before drawing.
enum Shape {
    /// A thick round-capped segment.
    Bar { a: Vec3, b: Vec3, width: f64, color: Rgb },
    /// A disc (a sphere seen from anywhere).
    Ball { c: Vec3, r: f64, color: Rgb },
    /// A box given by its 8 corners.
    Block { corners: [Vec3; 8], color: Rgb },
}

/// A view: which world axis runs to the right on screen and which way the camera looks.
#[derive(Clone, Copy)]
enum View {
    /// Camera in front of the robot (+x) looking back: the robot's left (+y) is on screen right.
    Front,
    /// Camera at the robot's right (-y) looking at it: forward (+x) is on screen right.
    Side,
}

impl View {
    fn horizontal(self, p: Vec3) -> f64 {
        match self {
            View::Front => p[1],
            View::Side => p[0],
        }
    }
    /// Distance from the camera up to a constant: larger is farther.
    fn depth(self, p: Vec3) -> f64 {
        match self {
            View::Front => -p[0],
            View::Side => p[1],
        }
    }
}

/// Draws HOAP-2 poses into a fixed-size RGBA buffer that is allocated once.
pub struct Renderer {
    pixmap: Pixmap,
    font: &'static FontRef<'static>,
    shapes: Vec<Shape>,
    order: Vec<(f64, usize)>,
    scale: f64,
}

impl Renderer {
    /// A renderer for `width` x `height` frames (the front view fills the left half, the side view
    /// the right half).
    pub fn new(width: u32, height: u32) -> Result<Renderer> {
        let pixmap = Pixmap::new(width, height)
            .ok_or_else(|| Error::config(format!("cannot allocate a {width}x{height} frame")))?;
        let font = text::font()?;
        // Fit 0.66 m across a half-frame and 0.64 m of height above the floor band.
        let scale = (width as f64 / 2.0 / 0.66).min((height as f64 - 48.0) / 0.64);
        Ok(Renderer { pixmap, font, shapes: Vec::with_capacity(64), order: Vec::with_capacity(64), scale })
    }

    /// Frame width (px).
    pub fn width(&self) -> u32 {
        self.pixmap.width()
    }

    /// Frame height (px).
    pub fn height(&self) -> u32 {
        self.pixmap.height()
    }

    /// Draws pose `q` with `title` at the top left and the time at the top right; returns the
    /// frame as RGBA bytes (opaque, row-major).
    pub fn render(&mut self, q: &Angles, title: &str, time_s: f64) -> &[u8] {
        let (w, h) = (self.pixmap.width() as f32, self.pixmap.height() as f32);
        // A non-finite angle would poison every pose below it; draw it as 0 instead.
        let q: Angles = std::array::from_fn(|i| if q[i].is_finite() { q[i] } else { 0.0 });
        let fk = standing_fk(&q);
        self.collect_shapes(&fk);
        let mut pen = Canvas::new(&mut self.pixmap, Transform::identity());
        pen.clear(BACKGROUND);
        let floor_y = h - 22.0;
        pen.rect(0.0, floor_y, w, h - floor_y, FLOOR);
        pen.rect(0.0, floor_y - 1.0, w, 2.0, FLOOR_EDGE);
        pen.rect(w / 2.0 - 0.5, 26.0, 1.0, floor_y - 30.0, FLOOR);

        for (panel, view) in [(0usize, View::Front), (1, View::Side)] {
            let cx = w as f64 * (0.25 + 0.5 * panel as f64);
            let centre = match view {
                View::Front => 0.0,
                View::Side => -0.02,
            };
            let proj = |p: Vec3| -> (f32, f32) {
                (
                    (cx + self.scale * (view.horizontal(p) - centre)) as f32,
                    (floor_y as f64 - self.scale * p[2]) as f32,
                )
            };
            // Shadow under the feet.
            let mid = |a: Vec3, b: Vec3| [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0, 0.0];
            let feet = mid(fk.point(Landmark::LeftSole), fk.point(Landmark::RightSole));
            let (sx, sy) = proj(feet);
            let sw = (self.scale * 0.13) as f32;
            pen.oval(sx, sy + 3.0, sw, 4.0, shade(FLOOR, 0.85));

            self.order.clear();
            for (k, s) in self.shapes.iter().enumerate() {
                let d = match s {
                    Shape::Bar { a, b, .. } => (view.depth(*a) + view.depth(*b)) / 2.0,
                    Shape::Ball { c, .. } => view.depth(*c),
                    Shape::Block { corners, .. } => corners.iter().map(|c| view.depth(*c)).sum::<f64>() / 8.0,
                };
                self.order.push((d, k));
            }
            // Farthest first (painter's algorithm); ties keep the insertion order.
            self.order.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
            for &(_, k) in &self.order {
                match &self.shapes[k] {
                    Shape::Bar { a, b, width, color } => {
                        let (p, q) = (proj(*a), proj(*b));
                        let wpx = (self.scale * width) as f32;
                        pen.line(p, q, wpx + 2.0, shade(*color, 0.55));
                        pen.line(p, q, wpx, *color);
                    }
                    Shape::Ball { c, r, color } => {
                        let (x, y) = proj(*c);
                        let rpx = (self.scale * r) as f32;
                        pen.disc(x, y, rpx + 1.0, shade(*color, 0.55));
                        pen.disc(x, y, rpx, *color);
                    }
                    Shape::Block { corners, color } => {
                        let pts: Vec<(f32, f32)> = corners.iter().map(|c| proj(*c)).collect();
                        fill_hull(&mut pen, &pts, *color, shade(*color, 0.55));
                    }
                }
            }
            let label = match view {
                View::Front => "front",
                View::Side => "side",
            };
            let lx = w * (0.5 * panel as f32) + 6.0;
            pen.text(self.font, label, (lx, h - 6.0), 12.0, TEXT);
        }
        pen.text(self.font, title, (6.0, 19.0), 17.0, TEXT);
        let t = format!("t = {time_s:.2} s");
        let tw = text::width(&t, 14.0);
        pen.text(self.font, &t, (w - tw - 6.0, 18.0), 14.0, TEXT);
        self.pixmap.data()
    }

    fn collect_shapes(&mut self, fk: &LinkPoses) {
        use Landmark::*;
        let s = &mut self.shapes;
        s.clear();
        let link = |name: &str| -> &Pose { &fk.links[link_index(name).unwrap_or(0)] };
        let block = |pose: &Pose, lo: Vec3, hi: Vec3| -> [Vec3; 8] {
            std::array::from_fn(|k| {
                let c = [
                    if k & 1 == 0 { lo[0] } else { hi[0] },
                    if k & 2 == 0 { lo[1] } else { hi[1] },
                    if k & 4 == 0 { lo[2] } else { hi[2] },
                ];
                pose.transform(c)
            })
        };
        s.push(Shape::Block {
            corners: block(link("torso"), [-0.085, -0.072, 0.0], [0.015, 0.072, 0.115]),
            color: TORSO,
        });
        s.push(Shape::Block {
            corners: block(link("pelvis"), [-0.08, -0.062, -0.07], [0.01, 0.062, -0.004]),
            color: shade(TORSO, 0.9),
        });
        s.push(Shape::Bar { a: fk.point(Neck), b: link("head").position, width: 0.03, color: TRIM });
        let head = fk.point(Head);
        s.push(Shape::Ball { c: head, r: 0.046, color: TORSO });
        // The visor marks where the robot faces.
        let hp = link("head");
        s.push(Shape::Block {
            corners: block(hp, [0.028, -0.032, 0.03], [0.05, 0.032, 0.058]),
            color: VISOR,
        });
        for (side, col) in [("l", LEFT), ("r", RIGHT)] {
            let (sh, el, ha, hip, kn, an) = if side == "l" {
                (LeftShoulder, LeftElbow, LeftHand, LeftHip, LeftKnee, LeftAnkle)
            } else {
                (RightShoulder, RightElbow, RightHand, RightHip, RightKnee, RightAnkle)
            };
            let (psh, pel, pha) = (fk.point(sh), fk.point(el), fk.point(ha));
            s.push(Shape::Ball { c: psh, r: 0.024, color: shade(col, 0.8) });
            s.push(Shape::Bar { a: psh, b: pel, width: 0.028, color: col });
            s.push(Shape::Bar { a: pel, b: pha, width: 0.024, color: col });
            s.push(Shape::Ball { c: pel, r: 0.009, color: JOINT_DOT });
            let hand = link(if side == "l" { "l_hand" } else { "r_hand" });
            s.push(Shape::Bar {
                a: pha,
                b: hand.transform([0.03, 0.0, 0.0]),
                width: 0.03,
                color: shade(col, 0.75),
            });
            let (phi, pkn, pan) = (fk.point(hip), fk.point(kn), fk.point(an));
            s.push(Shape::Bar { a: phi, b: pkn, width: 0.036, color: col });
            s.push(Shape::Bar { a: pkn, b: pan, width: 0.032, color: col });
            s.push(Shape::Ball { c: pkn, r: 0.01, color: JOINT_DOT });
            let foot = link(if side == "l" { "l_foot" } else { "r_foot" });
            s.push(Shape::Block {
                corners: block(foot, [-0.045, -0.032, -0.04], [0.07, 0.032, -0.014]),
                color: shade(col, 0.7),
            });
        }
    }
}

/// Forward kinematics with the torso placed so that the lower sole touches the floor (z = 0).
pub fn standing_fk(q: &Angles) -> LinkPoses {
    let fk = forward_kinematics(q, &Pose::IDENTITY);
    let low = fk.point(Landmark::LeftSole)[2].min(fk.point(Landmark::RightSole)[2]);
    let base = Pose { position: [0.0, 0.0, -low], ..Pose::IDENTITY };
    forward_kinematics(q, &base)
}

/// Fills the convex hull of `pts` and outlines it.
fn fill_hull(pen: &mut Canvas<'_>, pts: &[(f32, f32)], fill: Rgb, edge: Rgb) {
    let pts: Vec<[f32; 2]> = pts.iter().map(|&(x, y)| [x, y]).collect();
    let hull: Vec<(f32, f32)> =
        crate::util::geometry::convex_hull(&pts).into_iter().map(|q| (q[0], q[1])).collect();
    if hull.len() < 3 {
        return;
    }
    if let Some(path) = raster::polyline(&hull, true) {
        pen.fill(Some(path.clone()), fill);
        pen.outline(&path, 1.2, edge);
    }
}
