// The fields of a frame, shared by the GPU renderers (`render2d.wgsl`,
// `render3d.wgsl`; each is compiled as this file followed by its own):
// the primitives, the bin grid and `evaluate`, as
// `fields::FrameField::evaluate` computes them (same fold order, same
// formulas, f32), and the exact sRGB encoding. Every function here has a
// Rust twin of the same name, and the structs mirror `render::gpu_data`
// (a test checks their offsets with naga). The file that follows defines
// `streak_at(i, q)`, the streak source i's value at q (2D draws the streak
// layer; 3D has none).

const ISO: f32 = 0.5;
// Stands for f32::INFINITY (WGSL has no infinity literal); every comparison
// it takes part in goes the same way.
const BIG: f32 = 3.0e38;
const PI: f32 = 3.14159265358979323846;

// fields::index: the kind of an entry in its top 3 bits.
const KIND_SHIFT: u32 = 29u;
const INDEX_MASK: u32 = 0x1fffffffu;
const KIND_DROPLET: u32 = 0u;
const KIND_CONCAVE: u32 = 1u;
const KIND_BUBBLE: u32 = 2u;
const KIND_FOAM: u32 = 3u;
const KIND_STREAK: u32 = 4u;
const KIND_DISC: u32 = 5u;
const KIND_BODY: u32 = 6u;

const BLEND_OPPOSING: u32 = 0u;

struct FrameUniforms {
    // The bin grid (fields::ShapeIndex).
    origin: vec3<f32>,
    inv_cell: f32,
    dims: vec3<u32>,
    droplet_phi_max: f32,
    // The view (render::View2D) and the image.
    view_min: vec2<f32>,
    view_max: vec2<f32>,
    width: u32,
    height: u32,
    pixel: f32,
    half_width: f32,
    // Discs follow the skeleton nodes in `points`; bubbles follow the
    // concave rings in `rings` (2D) or the foam in `blobs` (solid, 3D).
    disc_base: u32,
    bubble_base: u32,
    bubbles_solid: u32,
    bubble_blend: u32,
    streak_strength: f32,
    streak_opacity: f32,
    streak_over: u32,
    // Body members follow the discs in `points` (weight in `reach`).
    body_base: u32,
    body_support: f32,
    body_radius: f32,
    body_enabled: u32,
    // 1: the output pixels are premultiplied (what a viewport texture holds).
    premultiply: u32,
    // Linear-light colours, straight alpha.
    background: vec4<f32>,
    water_fill: vec4<f32>,
    water_line: vec4<f32>,
    bubble_fill: vec4<f32>,
    bubble_line: vec4<f32>,
    foam_fill: vec4<f32>,
    foam_line: vec4<f32>,
    streak_color: vec4<f32>,
    // srgb_thresholds[n] = the least linear value that srgb::srgb8_of maps
    // to n or more (n = 1..255; [0] unused), four to a vector.
    srgb_thresholds: array<vec4<f32>, 64>,
}

// A skeleton node or a disc (fields::droplet::SkeletonNode).
struct Point {
    center: vec3<f32>,
    reach: f32,
}

// fields::shapes::DropletChunk.
struct Chunk {
    min: vec3<f32>,
    droplet: u32,
    max: vec3<f32>,
    first_node: u32,
    node_count: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

// fields::ring::Ring (concave particles, 2D bubbles).
struct Ring {
    center: vec3<f32>,
    r_e: f32,
    along: vec3<f32>,
    r_o: f32,
    up: vec3<f32>,
    phi_min: f32,
    phi_max: f32,
    offset: f32,
    asymmetric: u32,
    _pad: u32,
}

// fields::blob::Blob (foam, solid bubbles).
struct Blob {
    center: vec3<f32>,
    radius: f32,
    axis: vec3<f32>,
    k: f32,
    phi_max: f32,
    stretch: f32,
    _pad0: u32,
    _pad1: u32,
}

@group(0) @binding(0) var<uniform> frame: FrameUniforms;
@group(0) @binding(1) var<storage, read> starts: array<u32>;
@group(0) @binding(2) var<storage, read> entries: array<u32>;
@group(0) @binding(3) var<storage, read> points: array<Point>;
@group(0) @binding(4) var<storage, read> chunks: array<Chunk>;
@group(0) @binding(5) var<storage, read> rings: array<Ring>;
@group(0) @binding(6) var<storage, read> blobs: array<Blob>;

// fields::blend::Sample.
struct Sample {
    value: f32,
    gradient: vec3<f32>,
}

fn zero_sample() -> Sample {
    return Sample(0.0, vec3<f32>(0.0));
}

// ---------------------------------------------------------------- profile

// profile::hermite_basis: (h00, h10, h01, h11).
fn hermite_basis(t: f32) -> vec4<f32> {
    let t2 = t * t;
    let t3 = t2 * t;
    return vec4<f32>(2.0 * t3 - 3.0 * t2 + 1.0, t3 - 2.0 * t2 + t, -2.0 * t3 + 3.0 * t2, t3 - t2);
}

// profile::hermite_basis_derivative.
fn hermite_basis_derivative(t: f32) -> vec4<f32> {
    let t2 = t * t;
    return vec4<f32>(6.0 * t2 - 6.0 * t, 3.0 * t2 - 4.0 * t + 1.0, -6.0 * t2 + 6.0 * t, 3.0 * t2 - 2.0 * t);
}

// profile::hermite: (value, d/ds).
fn hermite(t: f32, len: f32, p0: f32, m0: f32, p1: f32, m1: f32) -> vec2<f32> {
    let h = hermite_basis(t);
    let d = hermite_basis_derivative(t);
    let value = h.x * p0 + h.y * len * m0 + h.z * p1 + h.w * len * m1;
    let slope = (d.x * p0 + d.y * len * m0 + d.z * p1 + d.w * len * m1) / max(len, 1e-12);
    return vec2<f32>(value, slope);
}

// profile::falloff: (φ_max (2h³ − 3h² + 1), its derivative) for h < 1.
fn falloff(h: f32, phi_max: f32) -> vec2<f32> {
    if h >= 1.0 {
        return vec2<f32>(0.0);
    }
    let h2 = h * h;
    return vec2<f32>(phi_max * (2.0 * h2 * h - 3.0 * h2 + 1.0), phi_max * (6.0 * h2 - 6.0 * h));
}

// ---------------------------------------------------------------- blend

fn blend_sum(a: Sample, b: Sample) -> Sample {
    return Sample(a.value + b.value, a.gradient + b.gradient);
}

fn blend_max_star(a: Sample, b: Sample) -> Sample {
    if abs(a.value) > abs(b.value) {
        return a;
    }
    return b;
}

fn blend_max(a: Sample, b: Sample) -> Sample {
    if a.value >= b.value {
        return a;
    }
    return b;
}

fn blend_opposing(a: Sample, b: Sample) -> Sample {
    if dot(a.gradient, b.gradient) <= 0.0 {
        return blend_sum(a, b);
    }
    return blend_max(a, b);
}

// ---------------------------------------------------------------- droplets

// The closest skeleton point: h = |q − c| / reach there.
struct Nearest {
    h: f32,
    c: vec3<f32>,
    reach: f32,
}

// droplet::nodes_h over points[first .. first + count].
fn nodes_h(first: u32, count: u32, q: vec3<f32>) -> Nearest {
    var best = Nearest(BIG, vec3<f32>(0.0), 1.0);
    var best_ratio = BIG;
    for (var k = 0u; k < count; k++) {
        let n = points[first + k];
        if n.reach > 0.0 {
            let o = q - n.center;
            let ratio = dot(o, o) / (n.reach * n.reach);
            if ratio < best_ratio {
                best_ratio = ratio;
                best = Nearest(0.0, n.center, n.reach);
            }
        }
    }
    for (var k = 0u; k + 1u < count; k++) {
        let a = points[first + k];
        let b = points[first + k + 1u];
        let s = b.center - a.center;
        let mid = a.center + 0.5 * s;
        let bound = 0.5 * length(s) + max(a.reach, b.reach);
        let qm = q - mid;
        if dot(qm, qm) >= bound * bound {
            continue;
        }
        let u = q - a.center;
        let aa = dot(u, u);
        let bb = dot(u, s);
        let cc = dot(s, s);
        let d = b.reach - a.reach;
        let denominator = cc * a.reach + bb * d;
        if abs(denominator) <= 1e-20 {
            continue;
        }
        let t = (bb * a.reach + d * aa) / denominator;
        if t <= 0.0 || t >= 1.0 {
            continue; // the minimum is at a node, already tested
        }
        let r = a.reach + t * d;
        if r <= 1e-12 {
            continue;
        }
        let ratio = max(aa - 2.0 * t * bb + t * t * cc, 0.0) / (r * r);
        if ratio < best_ratio {
            best_ratio = ratio;
            best = Nearest(0.0, a.center + s * t, r);
        }
    }
    best.h = sqrt(best_ratio);
    return best;
}

// droplet::falloff_at.
fn falloff_at(best: Nearest, q: vec3<f32>, phi_max: f32) -> Sample {
    if best.h >= 1.0 {
        return zero_sample();
    }
    let f = falloff(best.h, phi_max);
    let offset = q - best.c;
    let d = length(offset);
    var gradient = vec3<f32>(0.0);
    if d > 0.0 && best.reach > 0.0 {
        gradient = offset * (f.y / (d * best.reach));
    }
    return Sample(f.x, gradient);
}

// ---------------------------------------------------------------- rings

// ring::RingProfile::value: (φ(d), dφ/dd).
fn ring_value(ring: Ring, d: f32, phi_max: f32) -> vec2<f32> {
    if d >= ring.r_o {
        return vec2<f32>(0.0);
    }
    if ring.r_e <= 0.0 {
        let f = falloff(d / ring.r_o, phi_max);
        return vec2<f32>(f.x, f.y / ring.r_o);
    }
    let r_m = 0.5 * (ring.r_e + ring.r_o);
    if d <= r_m {
        return hermite(d / r_m, r_m, ring.phi_min, 0.0, phi_max, 0.0);
    }
    let len = ring.r_o - r_m;
    let end_slope = -sqrt(ring.r_e / ring.r_o) * phi_max / len;
    return hermite((d - r_m) / len, len, phi_max, 0.0, 0.0, end_slope);
}

// ring::Asymmetry::factor: the factor Ψ_v^(1/8) Ψ_⊥^4 and its gradient.
struct Factor {
    value: f32,
    gradient: vec3<f32>,
}

fn project(x_hat: vec3<f32>, w: vec3<f32>, d: f32) -> vec3<f32> {
    return (w - x_hat * dot(x_hat, w)) / d;
}

fn asymmetry_factor(ring: Ring, x_hat: vec3<f32>, d: f32) -> Factor {
    let raw_v = -dot(ring.along, x_hat) + ring.offset;
    let psi_v = clamp(raw_v, 0.0, 1.0);
    let psi_p = max(dot(ring.up, x_hat), 0.0);
    if psi_v <= 0.0 || psi_p <= 0.0 {
        return Factor(0.0, vec3<f32>(0.0));
    }
    let a_v = sqrt(sqrt(sqrt(psi_v)));
    let a_p = psi_p * psi_p * psi_p * psi_p;
    let value = a_v * a_p;
    var grad_psi_v = vec3<f32>(0.0);
    if raw_v > 0.0 && raw_v < 1.0 {
        grad_psi_v = -project(x_hat, ring.along, d);
    }
    let grad_psi_p = project(x_hat, ring.up, d);
    let gradient = value * (0.125 * grad_psi_v / psi_v + 4.0 * grad_psi_p / psi_p);
    return Factor(value, gradient);
}

// ring::Ring::evaluate.
fn ring_evaluate(ring: Ring, q: vec3<f32>) -> Sample {
    let offset = q - ring.center;
    let d = length(offset);
    if d >= ring.r_o {
        return zero_sample();
    }
    var x_hat = vec3<f32>(0.0);
    if d > 0.0 {
        x_hat = offset / d;
    }
    if ring.asymmetric == 0u {
        let v = ring_value(ring, d, ring.phi_max);
        return Sample(v.x, x_hat * v.y);
    }
    if d > 0.0 {
        let a = asymmetry_factor(ring, x_hat, d);
        // RingProfile::split: the profile is linear in φ_max.
        let zero = ring_value(ring, d, 0.0);
        let one = ring_value(ring, d, 1.0);
        let p = one - zero;
        let peak = ring.phi_max * a.value;
        let value = zero.x + peak * p.x;
        let gradient = x_hat * (zero.y + peak * p.y) + a.gradient * (ring.phi_max * p.x);
        return Sample(value, gradient);
    }
    return Sample(ring_value(ring, 0.0, 0.0).x, vec3<f32>(0.0));
}

// ---------------------------------------------------------------- blobs

// blob::Blob::evaluate.
fn blob_evaluate(blob: Blob, q: vec3<f32>) -> Sample {
    let offset = q - blob.center;
    let inv = 1.0 / (blob.k * blob.radius);
    let along = dot(blob.axis, offset);
    let squeeze = 1.0 / max(blob.stretch, 1.0);
    let metric = offset + blob.axis * (along * (squeeze - 1.0));
    let h = length(metric) * inv;
    if h >= 1.0 {
        return zero_sample();
    }
    let f = falloff(h, blob.phi_max);
    if h <= 0.0 {
        return Sample(f.x, vec3<f32>(0.0));
    }
    let mm = metric + blob.axis * (dot(blob.axis, metric) * (squeeze - 1.0));
    return Sample(f.x, mm * (f.y * inv * inv / h));
}

// ---------------------------------------------------------------- evaluate

// fields::Layers.
struct Layers {
    water: Sample,
    bubbles: Sample,
    foam: Sample,
    streak: f32,
}

// fields::body: the smooth surface of water bodies (kernel-weighted mean position).
struct BodySums {
    weight: f32,
    moment: vec3<f32>,
    weight_gradient: vec3<f32>,
    moment_gradient: mat3x3<f32>,
}

fn body_kernel(d2: f32) -> vec2<f32> {
    let s2 = frame.body_support * frame.body_support;
    let u = 1.0 - d2 / s2;
    if u <= 0.0 {
        return vec2<f32>(0.0);
    }
    return vec2<f32>(u * u * u, -6.0 * u * u / s2);
}

fn body_gather(sums: ptr<function, BodySums>, p: Point, q: vec3<f32>) {
    let offset = q - p.center;
    let k = body_kernel(dot(offset, offset));
    if k.x <= 0.0 {
        return;
    }
    let w = p.reach * k.x;
    let grad = offset * (p.reach * k.y);
    (*sums).weight += w;
    (*sums).moment += p.center * w;
    (*sums).weight_gradient += grad;
    (*sums).moment_gradient += mat3x3<f32>(p.center * grad.x, p.center * grad.y, p.center * grad.z);
}

fn body_finish(sums: BodySums, q: vec3<f32>) -> Sample {
    if sums.weight <= 0.0 {
        return zero_sample();
    }
    let inv = 1.0 / sums.weight;
    let mean = sums.moment * inv;
    let wg = sums.weight_gradient;
    let outer = mat3x3<f32>(mean * wg.x, mean * wg.y, mean * wg.z);
    let mean_jacobian = (sums.moment_gradient - outer) * inv;
    let identity = mat3x3<f32>(vec3<f32>(1.0, 0.0, 0.0), vec3<f32>(0.0, 1.0, 0.0), vec3<f32>(0.0, 0.0, 1.0));
    // The gathered surface measures alike every way: a 3D frame's sheets
    // are measured by its lattice (render3d.wgsl).
    return body_value_gradient_at(sums.weight, wg, mean - q, mean_jacobian - identity, vec4<f32>(0.0), 0.0);
}

// BodyKernel::distance: the distance from the members' mean given the
// offset o = x̄ − q, their sheet frame (unit normal, sheetness) and the
// sheet bridge; xyz: its derivative with respect to o, w: the distance.
fn body_distance(offset: vec3<f32>, sheet: vec4<f32>, bridge: f32) -> vec4<f32> {
    let a = sheet.w;
    if a <= 0.0 || bridge <= 0.0 {
        let d = length(offset);
        var unit = vec3<f32>(0.0);
        if d > 1e-12 {
            unit = offset / d;
        }
        return vec4<f32>(unit, d);
    }
    let n = sheet.xyz;
    let across = dot(offset, n);
    let along = offset - n * across;
    let len = length(along);
    let beyond = max(len - bridge, 0.0);
    let d = sqrt(across * across + (1.0 - a) * len * len + a * beyond * beyond);
    if d <= 1e-12 {
        return vec4<f32>(0.0, 0.0, 0.0, d);
    }
    var along_factor = 1.0 - a;
    if len > 1e-12 {
        along_factor = (1.0 - a) + a * beyond / len;
    }
    return vec4<f32>((n * across + along * along_factor) / d, d);
}

// BodyKernel::value_gradient_at: the value and gradient from the weight
// and its gradient, the offset x̄ − q and its Jacobian, the members' sheet
// frame and the sheet bridge.
fn body_value_gradient_at(weight: f32, weight_gradient: vec3<f32>, offset: vec3<f32>, offset_jacobian: mat3x3<f32>, sheet: vec4<f32>, bridge: f32) -> Sample {
    if weight <= 0.0 {
        return zero_sample();
    }
    let distance = body_distance(offset, sheet, bridge);
    let d = distance.w;
    let slope = 1.0 / (2.0 * max(frame.body_support - frame.body_radius, 1e-6 * frame.body_support));
    let base = 0.5 + (frame.body_radius - d) * slope;
    if base <= 0.0 {
        return zero_sample();
    }
    let grad_d = transpose(offset_jacobian) * distance.xyz;
    let grad_base = -slope * grad_d;
    let full = body_kernel(frame.body_radius * frame.body_radius).x;
    if weight >= full {
        return Sample(base, grad_base);
    }
    let c = weight / full;
    return Sample(c * base, c * grad_base + base * weight_gradient / full);
}

// index::ShapeIndex::at: the range of `entries` listing what may reach q.
fn cell_range(q: vec3<f32>) -> vec2<u32> {
    let c = (q - frame.origin) * frame.inv_cell;
    let planar = frame.dims.z == 1u;
    if c.x < 0.0 || c.y < 0.0 || (!planar && c.z < 0.0) {
        return vec2<u32>(0u);
    }
    // Compared as floats first: truncation is floor inside the grid.
    if c.x >= f32(frame.dims.x) || c.y >= f32(frame.dims.y) || (!planar && c.z >= f32(frame.dims.z)) {
        return vec2<u32>(0u);
    }
    let x = u32(c.x);
    let y = u32(c.y);
    var z = 0u;
    if !planar {
        z = u32(c.z);
    }
    if x >= frame.dims.x || y >= frame.dims.y || z >= frame.dims.z {
        return vec2<u32>(0u);
    }
    let cell = (z * frame.dims.y + y) * frame.dims.x + x;
    return vec2<u32>(starts[cell], starts[cell + 1u]);
}

// fields::FrameField::evaluate: each state's contributions folded in id order.
fn evaluate(q: vec3<f32>) -> Layers {
    return evaluate_with(q, true, false, zero_sample());
}

// fields::FrameField::evaluate_with: with or without the streak, and with
// the body surface gathered from its members or `body_value` given (from
// the 3D renderer's lattice; members end a cell's list, so the walk stops
// at the first one).
fn evaluate_with(q: vec3<f32>, with_streak: bool, body_given: bool, body_sample: Sample) -> Layers {
    let phi_max = frame.droplet_phi_max;
    var droplets = zero_sample();
    // The droplet whose chunks are being visited, and its closest point so far.
    var current = 0xffffffffu;
    var best = Nearest(BIG, vec3<f32>(0.0), 0.0);
    var body = BodySums(0.0, vec3<f32>(0.0), vec3<f32>(0.0), mat3x3<f32>(vec3<f32>(0.0), vec3<f32>(0.0), vec3<f32>(0.0)));
    var concave = zero_sample();
    var bubbles = zero_sample();
    var has_bubbles = false;
    var foam = zero_sample();
    var streak = 0.0;
    let range = cell_range(q);
    for (var e = range.x; e < range.y; e++) {
        let entry = entries[e];
        let kind = entry >> KIND_SHIFT;
        let i = entry & INDEX_MASK;
        if kind == KIND_DROPLET {
            let c = chunks[i];
            if c.droplet != current {
                if best.h < 1.0 {
                    droplets = blend_sum(droplets, falloff_at(best, q, phi_max));
                }
                current = c.droplet;
                best = Nearest(BIG, vec3<f32>(0.0), 0.0);
            }
            if !(any(q < c.min) || any(q > c.max)) {
                let candidate = nodes_h(c.first_node, c.node_count, q);
                if candidate.h < best.h {
                    best = candidate;
                }
            }
        } else if kind == KIND_DISC {
            let d = points[frame.disc_base + i];
            let offset = q - d.center;
            let d2 = dot(offset, offset);
            let r2 = d.reach * d.reach;
            if d2 < r2 {
                let dist = sqrt(d2);
                let f = falloff(dist / d.reach, phi_max);
                var g = vec3<f32>(0.0);
                if dist > 0.0 {
                    g = offset * (f.y / (dist * d.reach));
                }
                droplets = blend_sum(droplets, Sample(f.x, g));
            }
        } else if kind == KIND_BODY {
            if body_given {
                break;
            }
            if frame.body_enabled != 0u {
                body_gather(&body, points[frame.body_base + i], q);
            }
        } else if kind == KIND_CONCAVE {
            let s = ring_evaluate(rings[i], q);
            if s.value != 0.0 {
                concave = blend_max_star(concave, s);
            }
        } else if kind == KIND_BUBBLE {
            var s: Sample;
            if frame.bubbles_solid != 0u {
                s = blob_evaluate(blobs[frame.bubble_base + i], q);
            } else {
                s = ring_evaluate(rings[frame.bubble_base + i], q);
            }
            if s.value != 0.0 {
                if !has_bubbles {
                    bubbles = s;
                    has_bubbles = true;
                } else if frame.bubble_blend == BLEND_OPPOSING {
                    bubbles = blend_opposing(bubbles, s);
                } else {
                    bubbles = blend_max(bubbles, s);
                }
            }
        } else if kind == KIND_FOAM {
            let s = blob_evaluate(blobs[i], q);
            if s.value != 0.0 {
                foam = blend_max(foam, s);
            }
        } else if kind == KIND_STREAK {
            if with_streak {
                streak += streak_at(i, q);
            }
        }
    }
    if best.h < 1.0 {
        droplets = blend_sum(droplets, falloff_at(best, q, phi_max));
    }
    if frame.body_enabled != 0u {
        if body_given {
            droplets = blend_max(droplets, body_sample);
        } else {
            droplets = blend_max(droplets, body_finish(body, q));
        }
    }
    return Layers(blend_sum(droplets, concave), bubbles, foam, streak);
}


fn threshold(n: u32) -> f32 {
    return frame.srgb_thresholds[n >> 2u][n & 3u];
}

// egui's premultiplication of 8-bit sRGB by 8-bit alpha (rounded).
fn premultiplied(rgb: vec3<u32>, alpha: u32) -> vec3<u32> {
    return (rgb * alpha + vec3<u32>(127u)) / 255u;
}

// srgb::to_srgb8 (render/srgb.rs), exactly: the largest n whose threshold `linear` reaches.
fn to_srgb8(linear: f32) -> u32 {
    var n = 0u;
    for (var step = 128u; step > 0u; step = step >> 1u) {
        let next = n + step;
        if next <= 255u && linear >= threshold(next) {
            n = next;
        }
    }
    return n;
}
