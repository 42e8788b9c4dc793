// The GPU 3D renderer, compiled after `fields.wgsl`: the twin of the CPU ray
// caster `render::cpu3d::render_3d` (DESIGN.md §7, paper §5.2–5.3). Every
// function names its Rust twin; `render::gpu_data::View3D` mirrors `View3D`.
//
// Four passes (entry points):
// - `body_lattice`: the body surface's sums (offset x̄ − q, Σw) and the
//   members' sheet frame (two vec4s a point) at the
//   (n+1)³ lattice points of every index cell that lists body members, as
//   `render::body_lattice::BodyLattice` computes them (the CPU builds them
//   on demand; here every block is built, one invocation per point);
// - `lattice_bounds`: per such cell, bounds of the interpolated body
//   surface over the cell (`BodyLattice::cell_bound`, and the matching
//   lower bound for rays inside the water);
// - `trace`: one invocation per sample (antialias² per pixel): the ray
//   marches the index cells every half grid spacing — empty cells and
//   the halo cells the lattice bounds away from the surface are jumped
//   over, as on the CPU — testing each drawn layer's side on the field
//   (the body surface from the lattice, everything else exact: the value
//   the CPU's refinement and its exact cells use; the CPU's trilinear
//   bricks only decide where it looks), refines a change of side by
//   bisection down to a quarter of the pixel's footprint and a secant
//   step, and shades the hit (exact gradient, surface pattern, toon
//   bands, bubbles from under water);
// - `finish`: per pixel, the silhouette lines over its samples, their
//   average and the exact sRGB encoding of the CPU.

const MARGIN: f32 = 0.1;
const MAX_BUBBLES: u32 = 4u;
const NONE: u32 = 0xffffffffu;

// View3D::cell_class_base: per index cell, how rays treat it (`CellKind`)
// in the low byte, and above it the Chebyshev distance in cells to the
// nearest cell that is not empty (`grid3d::empty_distances`).
const CELL_EMPTY: u32 = 0u;
const CELL_EXACT: u32 = 1u;
const CELL_MIXED: u32 = 2u;
const CELL_BODY: u32 = 3u;

// state::ParticleState.
const STATE_CONCAVE: u32 = 1u;
const STATE_BUBBLE: u32 = 2u;

const WATER: u32 = 0u;
const FOAM: u32 = 1u;
const BUBBLES: u32 = 2u;

struct View3D {
    // The camera (render::Camera): eye and axes.
    eye: vec3<f32>,
    pixel_angle: f32,
    right: vec3<f32>,
    tan_half: f32,
    up: vec3<f32>,
    aspect: f32,
    backward: vec3<f32>,
    inv_aa: f32,
    width: u32,
    height: u32,
    samples_x: u32,
    samples_y: u32,
    aa: u32,
    // Bit l: layer l is drawn / the eye is inside it.
    drawn: u32,
    start_inside: u32,
    under_water: u32,
    // The grid's box and its cell size, the sample spacing.
    grid_min: vec3<f32>,
    cell: f32,
    grid_max: vec3<f32>,
    spacing: f32,
    grid_inv_cell: f32,
    // Offsets into `starts` (u32 tables after the index's cell starts).
    cell_class_base: u32,
    lattice_slot_base: u32,
    lattice_cells_base: u32,
    // The body lattice: intervals per cell edge, cells, the offset of the
    // bounds in `lattice`, spacing, 1 when there is one.
    lattice_n: u32,
    lattice_slots: u32,
    lattice_bound_base: u32,
    lattice_spacing: f32,
    body_lattice: u32,
    // The air index: particles in `points` (position, air) from air_base in
    // cell order, cell starts and packed (index << 3 | state) in `starts`.
    air_base: u32,
    air_starts_base: u32,
    air_state_base: u32,
    air_count: u32,
    // BodyKernel::sheet_bridge (0: the lattice has no sheet frames).
    lattice_sheet_bridge: f32,
    _pad1: u32,
    _pad2: u32,
    air_origin: vec3<f32>,
    air_inv_cell: f32,
    air_dims: vec3<u32>,
    air_reach: f32,
    // The pattern (render::pattern::Pattern), linear-light colours.
    pattern_up: vec3<f32>,
    pattern_ce: f32,
    pattern_e1: vec3<f32>,
    pattern_tolerance: f32,
    pattern_e2: vec3<f32>,
    crest_falloff: f32,
    band_axis: vec3<f32>,
    band_frequency: f32,
    pattern_weights: vec3<f32>,
    hard_cutoff: u32,
    pattern_water: vec3<f32>,
    pattern: u32,
    crest_colour: vec3<f32>,
    ambient: f32,
    wall_a: vec3<f32>,
    specular: f32,
    wall_b: vec3<f32>,
    shininess: f32,
    // The style (cpu3d::Style).
    light: vec3<f32>,
    toon_bands: u32,
    water: vec3<f32>,
    bubble_opacity: f32,
    foam: vec3<f32>,
    half_width: f32,
    bubble: vec3<f32>,
    depth_jump: f32,
    background: vec4<f32>,
    water_line: vec4<f32>,
    foam_line: vec4<f32>,
    silhouettes: u32,
    _pad3: u32,
    _pad4: u32,
    _pad5: u32,
}

// cpu3d::SampleOut: premultiplied linear colour, depth, surface (0 none,
// 1 water, 2 foam).
struct Shaded {
    colour: vec4<f32>,
    depth: f32,
    surface: u32,
}

// A Shaded sample as stored between the passes, the colour / 4 as four
// 16-bit fractions (steps of 6e-5 in linear light, finer than the sRGB
// encoding's finest step, 3e-4; shaded values stay below 4), 16 bytes a
// sample: 2560×1440 samples fit in 64 MB.
struct SampleOut {
    colour: vec2<u32>,
    depth: f32,
    surface: u32,
}

fn store(s: Shaded) -> SampleOut {
    let c = s.colour * 0.25;
    return SampleOut(vec2<u32>(pack2x16unorm(c.xy), pack2x16unorm(c.zw)), s.depth, s.surface);
}

fn colour_of(s: SampleOut) -> vec4<f32> {
    return 4.0 * vec4<f32>(unpack2x16unorm(s.colour.x), unpack2x16unorm(s.colour.y));
}

@group(0) @binding(7) var<storage, read> lattice: array<vec4<f32>>;
@group(0) @binding(8) var<storage, read_write> samples: array<SampleOut>;
@group(0) @binding(9) var<uniform> view: View3D;
@group(0) @binding(10) var<storage, read> samples_in: array<SampleOut>;
// RGBA8 (sRGB, straight alpha), one u32 a pixel, rows top to bottom.
@group(0) @binding(11) var<storage, read_write> pixels: array<u32>;
@group(0) @binding(12) var<storage, read_write> lattice_out: array<vec4<f32>>;

// 3D frames have no streak layer.
fn streak_at(i: u32, q: vec3<f32>) -> f32 {
    return 0.0;
}

fn bit(mask: u32, l: u32) -> bool {
    return ((mask >> l) & 1u) != 0u;
}

// ---------------------------------------------------------------- body lattice

// util::symmetric3::eigenvalues: ascending (Smith 1961); `d` the diagonal,
// `o` the off-diagonal (xy, xz, yz).
fn eigenvalues(d: vec3<f32>, o: vec3<f32>) -> vec3<f32> {
    let p1 = dot(o, o);
    let q = (d.x + d.y + d.z) / 3.0;
    if p1 <= 1e-12 * max(q * q, 1.17549435e-38) {
        let lo = min(min(d.x, d.y), d.z);
        let hi = max(max(d.x, d.y), d.z);
        return vec3<f32>(lo, d.x + d.y + d.z - lo - hi, hi);
    }
    let e = d - vec3<f32>(q);
    let p2 = dot(e, e) + 2.0 * p1;
    let p = sqrt(p2 / 6.0);
    let b = mat3x3<f32>(vec3<f32>(e.x, o.x, o.y), vec3<f32>(o.x, e.y, o.z), vec3<f32>(o.y, o.z, e.z)) * (1.0 / p);
    let r = clamp(determinant(b) / 2.0, -1.0, 1.0);
    let phi = acos(r) / 3.0;
    let hi = q + 2.0 * p * cos(phi);
    let lo = q + 2.0 * p * cos(phi + 2.0 * 1.0471975512);
    return vec3<f32>(lo, 3.0 * q - hi - lo, hi);
}

// util::symmetric3::eigenvector.
fn eigenvector(d: vec3<f32>, o: vec3<f32>, lambda: f32) -> vec3<f32> {
    let r0 = vec3<f32>(d.x - lambda, o.x, o.y);
    let r1 = vec3<f32>(o.x, d.y - lambda, o.z);
    let r2 = vec3<f32>(o.y, o.z, d.z - lambda);
    var best = cross(r0, r1);
    let c02 = cross(r0, r2);
    if dot(c02, c02) > dot(best, best) {
        best = c02;
    }
    let c12 = cross(r1, r2);
    if dot(c12, c12) > dot(best, best) {
        best = c12;
    }
    let scale = dot(r0, r0) + dot(r1, r1) + dot(r2, r2);
    let len2 = dot(best, best);
    if len2 > 1e-12 * scale * scale && len2 > 0.0 {
        return best * inverseSqrt(len2);
    }
    let a = abs(d - vec3<f32>(lambda));
    if a.x <= a.y && a.x <= a.z {
        return vec3<f32>(1.0, 0.0, 0.0);
    }
    if a.y <= a.z {
        return vec3<f32>(0.0, 1.0, 0.0);
    }
    return vec3<f32>(0.0, 0.0, 1.0);
}

fn smooth_between(lo: f32, hi: f32, x: f32) -> f32 {
    let t = clamp((x - lo) / (hi - lo), 0.0, 1.0);
    return t * t * (3.0 - 2.0 * t);
}

// fields::body::sheet_frame_of: the least axis of a covariance and how
// much of a sheet it is (FLAT_FULL, FLAT_NONE, SPREAD_NONE, SPREAD_FULL).
fn sheet_frame_of(d: vec3<f32>, o: vec3<f32>) -> vec4<f32> {
    let e = eigenvalues(d, o);
    if e.z <= 0.0 {
        return vec4<f32>(0.0);
    }
    let flat = sqrt(max(e.x, 0.0) / e.z);
    let spread = sqrt(max(e.y, 0.0) / e.z);
    let a = (1.0 - smooth_between(0.15, 0.28, flat)) * smooth_between(0.3, 0.45, spread);
    if a <= 0.0 {
        return vec4<f32>(0.0);
    }
    return vec4<f32>(eigenvector(d, o, e.x), a);
}

// body_lattice::interpolate_sheet: the eight corners' normals (x fastest)
// weighted by trilinear weight and sheetness, turned to the side of the
// most sheet-like corner's, summed.
fn interpolate_sheet(corners: array<vec4<f32>, 8>, t: vec3<f32>) -> vec4<f32> {
    var reference = vec4<f32>(0.0);
    for (var k = 0u; k < 8u; k++) {
        if corners[k].w > reference.w {
            reference = corners[k];
        }
    }
    if reference.w <= 0.0 {
        return vec4<f32>(0.0);
    }
    var sum = vec3<f32>(0.0);
    for (var k = 0u; k < 8u; k++) {
        let c = corners[k];
        if c.w <= 0.0 {
            continue;
        }
        let wx = select(1.0 - t.x, t.x, (k & 1u) != 0u);
        let wy = select(1.0 - t.y, t.y, (k & 2u) != 0u);
        let wz = select(1.0 - t.z, t.z, (k & 4u) != 0u);
        let side = select(1.0, -1.0, dot(c.xyz, reference.xyz) < 0.0);
        sum += c.xyz * (side * wx * wy * wz * c.w);
    }
    let a = length(sum);
    if a <= 1e-6 {
        return vec4<f32>(0.0);
    }
    return vec4<f32>(sum / a, min(a, 1.0));
}

// fields::body::BodyKernel::value_at_distance.
fn body_value_at(weight: f32, distance: f32) -> f32 {
    if weight <= 0.0 {
        return 0.0;
    }
    let slope = 1.0 / (2.0 * max(frame.body_support - frame.body_radius, 1e-6 * frame.body_support));
    let base = 0.5 + (frame.body_radius - distance) * slope;
    if base <= 0.0 {
        return 0.0;
    }
    let full = body_kernel(frame.body_radius * frame.body_radius).x;
    return base * min(weight / full, 1.0);
}

fn cell_coords(flat: u32) -> vec3<u32> {
    let x = flat % frame.dims.x;
    let y = (flat / frame.dims.x) % frame.dims.y;
    let z = flat / (frame.dims.x * frame.dims.y);
    return vec3<u32>(x, y, z);
}

// A linear invocation index over a 2D dispatch of 64-wide workgroups.
fn linear_id(group: vec3<u32>, local: u32, groups: vec3<u32>) -> u32 {
    return (group.y * groups.x + group.x) * 64u + local;
}

// BodyLattice::owned_points: the sums at one point of a cell's block, in
// the cell's list order, relative to the cell's lattice corner.
@compute @workgroup_size(64, 1, 1)
fn body_lattice(
    @builtin(workgroup_id) group: vec3<u32>,
    @builtin(local_invocation_index) local: u32,
    @builtin(num_workgroups) groups: vec3<u32>,
) {
    let n = view.lattice_n;
    let m = n + 1u;
    let per = m * m * m;
    let id = linear_id(group, local, groups);
    let slot = id / per;
    if slot >= view.lattice_slots {
        return;
    }
    let at = id % per;
    let i = at % m;
    let j = (at / m) % m;
    let k = at / (m * m);
    let flat = starts[view.lattice_cells_base + slot];
    let c = cell_coords(flat);
    let h = view.lattice_spacing;
    let corner = frame.origin + vec3<f32>(c * n) * h;
    let q = vec3<f32>(f32(i), f32(j), f32(k)) * h;
    let s2 = frame.body_support * frame.body_support;
    let sheets = view.lattice_sheet_bridge > 0.0;
    var sum = vec4<f32>(0.0);
    // Σ w (x − q)(x − q)ᵀ: the diagonal and (xy, xz, yz).
    var diagonal = vec3<f32>(0.0);
    var off = vec3<f32>(0.0);
    for (var e = starts[flat]; e < starts[flat + 1u]; e++) {
        let entry = entries[e];
        if (entry >> KIND_SHIFT) != KIND_BODY {
            continue;
        }
        let b = points[frame.body_base + (entry & INDEX_MASK)];
        let x = b.center - corner;
        let dz = x.z - f32(k) * h;
        let dy = x.y - f32(j) * h;
        let dx = x.x - f32(i) * h;
        let d2 = dz * dz + dy * dy + dx * dx;
        if d2 >= s2 {
            continue;
        }
        let w = b.reach * body_kernel(d2).x;
        sum += vec4<f32>(x, 1.0) * w;
        if sheets {
            let dv = vec3<f32>(dx, dy, dz);
            let wd = dv * w;
            diagonal += wd * dv;
            off += vec3<f32>(wd.x * dv.y, wd.x * dv.z, wd.y * dv.z);
        }
    }
    var out = vec4<f32>(0.0);
    var sheet = vec4<f32>(0.0);
    if sum.w > 0.0 {
        let offset = sum.xyz / sum.w - q;
        out = vec4<f32>(offset, sum.w);
        // BodyKernel::sheet_frame: the covariance, moments less o oᵀ.
        if sheets && (any(diagonal != vec3<f32>(0.0)) || any(off != vec3<f32>(0.0))) {
            let inv = 1.0 / sum.w;
            let cd = diagonal * inv - offset * offset;
            let co = off * inv - vec3<f32>(offset.x * offset.y, offset.x * offset.z, offset.y * offset.z);
            sheet = sheet_frame_of(cd, co);
            // Near the sheet's plane only, and not beyond a rim
            // (BodyKernel::sheet_frame; RIM_FULL 1.8, RIM_NONE 2.8).
            let across = dot(offset, sheet.xyz);
            let near = 1.0 - smooth_between(frame.body_radius, 2.0 * frame.body_radius, abs(across));
            let along = offset - sheet.xyz * across;
            let along_length = length(along);
            var inside = 1.0;
            if along_length > 1e-6 * frame.body_radius {
                let u = along / along_length;
                let variance = dot(cd, u * u)
                    + 2.0 * (co.x * u.x * u.y + co.y * u.x * u.z + co.z * u.y * u.z);
                let spread_along = max(sqrt(max(variance, 0.0)), 1e-6 * frame.body_radius);
                inside = 1.0 - smooth_between(1.8, 2.8, along_length / spread_along);
            }
            // A faint sheet counts as none (MIN_SHEETNESS 0.2).
            sheet.w = (sheet.w * near * inside - 0.2) / 0.8;
            if sheet.w <= 0.0 {
                sheet = vec4<f32>(0.0);
            }
        }
    }
    lattice_out[2u * (slot * per + at)] = out;
    lattice_out[2u * (slot * per + at) + 1u] = sheet;
}

// BodyLattice::cell_bound (x) and the matching lower bound (y): the
// interpolated sums are convex combinations of the block's points.
@compute @workgroup_size(64, 1, 1)
fn lattice_bounds(
    @builtin(workgroup_id) group: vec3<u32>,
    @builtin(local_invocation_index) local: u32,
    @builtin(num_workgroups) groups: vec3<u32>,
) {
    let slot = linear_id(group, local, groups);
    if slot >= view.lattice_slots {
        return;
    }
    let m = view.lattice_n + 1u;
    let per = m * m * m;
    var lo = vec4<f32>(BIG);
    var hi = vec4<f32>(-BIG);
    var sheetness = 0.0;
    for (var p = 0u; p < per; p++) {
        let v = lattice_out[2u * (slot * per + p)];
        lo = min(lo, v);
        hi = max(hi, v);
        sheetness = max(sheetness, lattice_out[2u * (slot * per + p) + 1u].w);
    }
    let nearest = clamp(vec3<f32>(0.0), lo.xyz, hi.xyz);
    let farthest = max(abs(lo.xyz), abs(hi.xyz));
    let near_distance = max(length(nearest) - sheetness * view.lattice_sheet_bridge, 0.0);
    let upper = body_value_at(hi.w, near_distance);
    let lower = body_value_at(lo.w, length(farthest));
    lattice_out[view.lattice_bound_base + slot] = vec4<f32>(upper, lower, 0.0, 0.0);
}

fn lattice_slot(c: vec3<u32>) -> u32 {
    let flat = (c.z * frame.dims.y + c.y) * frame.dims.x + c.x;
    return starts[view.lattice_slot_base + flat];
}

// BodyLattice::sums: the sums (offset x̄ − q, Σw) interpolated trilinearly
// in the cell's block, and the sheet frame between its points; `found`
// false outside every member's reach.
struct LatticeSums {
    found: bool,
    sums: vec4<f32>,
    sheet: vec4<f32>,
}

fn lattice_point(base: u32, i: u32) -> vec4<f32> {
    return lattice[2u * (base + i)];
}

fn lattice_sheet(base: u32, i: u32) -> vec4<f32> {
    return lattice[2u * (base + i) + 1u];
}

fn lattice_sums(p: vec3<f32>) -> LatticeSums {
    let none = LatticeSums(false, vec4<f32>(0.0), vec4<f32>(0.0));
    let f = (p - frame.origin) * view.grid_inv_cell;
    if any(f < vec3<f32>(0.0)) {
        return none;
    }
    if any(f >= vec3<f32>(frame.dims)) {
        return none;
    }
    let c = min(vec3<u32>(f), frame.dims - vec3<u32>(1u));
    let slot = lattice_slot(c);
    if slot == NONE {
        return none;
    }
    let n = view.lattice_n;
    let m = n + 1u;
    let nf = f32(n);
    let local = clamp((f - vec3<f32>(c)) * nf, vec3<f32>(0.0), vec3<f32>(nf));
    let i = min(vec3<u32>(local), vec3<u32>(n - 1u));
    let t = local - vec3<f32>(i);
    let base = slot * m * m * m;
    let c000 = (i.z * m + i.y) * m + i.x;
    let c010 = (i.z * m + i.y + 1u) * m + i.x;
    let c001 = ((i.z + 1u) * m + i.y) * m + i.x;
    let c011 = ((i.z + 1u) * m + i.y + 1u) * m + i.x;
    let x00 = mix(lattice_point(base, c000), lattice_point(base, c000 + 1u), t.x);
    let x10 = mix(lattice_point(base, c010), lattice_point(base, c010 + 1u), t.x);
    let x01 = mix(lattice_point(base, c001), lattice_point(base, c001 + 1u), t.x);
    let x11 = mix(lattice_point(base, c011), lattice_point(base, c011 + 1u), t.x);
    var sheet = vec4<f32>(0.0);
    if view.lattice_sheet_bridge > 0.0 {
        let corners = array<vec4<f32>, 8>(
            lattice_sheet(base, c000), lattice_sheet(base, c000 + 1u),
            lattice_sheet(base, c010), lattice_sheet(base, c010 + 1u),
            lattice_sheet(base, c001), lattice_sheet(base, c001 + 1u),
            lattice_sheet(base, c011), lattice_sheet(base, c011 + 1u),
        );
        sheet = interpolate_sheet(corners, t);
    }
    return LatticeSums(true, mix(mix(x00, x10, t.y), mix(x01, x11, t.y), t.z), sheet);
}

// BodyLattice::value.
fn lattice_value(p: vec3<f32>) -> f32 {
    let s = lattice_sums(p);
    if !s.found {
        return 0.0;
    }
    let d = body_distance(s.sums.xyz, s.sheet, view.lattice_sheet_bridge).w;
    return body_value_at(s.sums.w, d);
}

// BodyLattice::value_gradient: the sums' derivatives by central differences
// over one lattice spacing (one-sided where a neighbour has no members).
fn lattice_value_gradient(p: vec3<f32>) -> Sample {
    let at = lattice_sums(p);
    if !at.found {
        return zero_sample();
    }
    let h = view.lattice_spacing;
    var d: array<vec4<f32>, 3>;
    for (var axis = 0u; axis < 3u; axis++) {
        var step = vec3<f32>(0.0);
        step[axis] = h;
        let ahead = lattice_sums(p + step);
        let behind = lattice_sums(p - step);
        var derivative = vec4<f32>(0.0);
        if ahead.found && behind.found {
            derivative = (ahead.sums - behind.sums) / (2.0 * h);
        } else if ahead.found {
            derivative = (ahead.sums - at.sums) / h;
        } else if behind.found {
            derivative = (at.sums - behind.sums) / h;
        }
        d[axis] = derivative;
    }
    let weight_gradient = vec3<f32>(d[0].w, d[1].w, d[2].w);
    let offset_jacobian = mat3x3<f32>(d[0].xyz, d[1].xyz, d[2].xyz);
    return body_value_gradient_at(at.sums.w, weight_gradient, at.sums.xyz, offset_jacobian, at.sheet, view.lattice_sheet_bridge);
}

// ---------------------------------------------------------------- rays

struct Ray {
    origin: vec3<f32>,
    direction: vec3<f32>,
}

fn ray_at(ray: Ray, t: f32) -> vec3<f32> {
    return ray.origin + ray.direction * t;
}

// Camera::ray through sample position (x, y) of the image.
fn camera_ray(x: f32, y: f32) -> Ray {
    let u = (2.0 * (x + 0.5) / f32(view.width) - 1.0) * view.tan_half * view.aspect;
    let v = (1.0 - 2.0 * (y + 0.5) / f32(view.height)) * view.tan_half;
    return Ray(view.eye, normalize(view.right * u + view.up * v - view.backward));
}

// 1 / d per component, ±BIG for a zero component (Vec3::recip's ±∞).
fn recip(d: vec3<f32>) -> vec3<f32> {
    let big = select(vec3<f32>(-BIG), vec3<f32>(BIG), d >= vec3<f32>(0.0));
    return select(1.0 / d, big, d == vec3<f32>(0.0));
}

// FieldGrid::exact: the layer values (water, foam, bubbles) at p.
fn exact(p: vec3<f32>) -> vec3<f32> {
    var l: Layers;
    if view.body_lattice != 0u {
        l = evaluate_with(p, false, true, Sample(lattice_value(p), vec3<f32>(0.0)));
    } else {
        l = evaluate_with(p, false, false, zero_sample());
    }
    return vec3<f32>(l.water.value, l.foam.value, l.bubbles.value);
}

// FieldGrid::sample, with the field in place of the bricks: `skip` with
// the ray parameter where the ray leaves an empty cell (or a halo cell
// whose bound keeps every drawn layer on the ray's side), else the values.
struct CellSample {
    skip: bool,
    exit: f32,
    values: vec3<f32>,
}

fn cell_exit(ray: Ray, inv: vec3<f32>, c: vec3<u32>, t: f32) -> f32 {
    let corner = frame.origin + vec3<f32>(c) * view.cell;
    let far = corner + select(vec3<f32>(0.0), vec3<f32>(view.cell), ray.direction > vec3<f32>(0.0));
    let along = select((far - ray.origin) * inv, vec3<f32>(BIG), ray.direction == vec3<f32>(0.0));
    return max(min(min(along.x, along.y), along.z), t);
}

fn sample_at(ray: Ray, inv: vec3<f32>, t: f32, inside: u32) -> CellSample {
    let p = ray_at(ray, t);
    let f = (p - frame.origin) * view.grid_inv_cell;
    if any(f < vec3<f32>(0.0)) || any(f >= vec3<f32>(frame.dims)) {
        return CellSample(false, 0.0, vec3<f32>(0.0));
    }
    let c = min(vec3<u32>(f), frame.dims - vec3<u32>(1u));
    let flat = (c.z * frame.dims.y + c.y) * frame.dims.x + c.x;
    let packed = starts[view.cell_class_base + flat];
    let kind_of_cell = packed & 0xffu;
    if kind_of_cell == CELL_EMPTY {
        // The cells within (reach − 1) of this one are empty too.
        let reach = packed >> 8u;
        let far = t + f32(max(reach, 1u) - 1u) * view.cell;
        return CellSample(true, max(cell_exit(ray, inv, c, t), far), vec3<f32>(0.0));
    }
    if kind_of_cell == CELL_BODY {
        // Only members: the water is the body surface; foam and bubbles are 0.
        let bound = lattice[view.lattice_bound_base + lattice_slot(c)];
        var settled = true;
        if bit(view.drawn, WATER) {
            if bit(inside, WATER) {
                settled = bound.y >= ISO + MARGIN;
            } else {
                settled = bound.x < ISO - MARGIN;
            }
        }
        for (var l = FOAM; l <= BUBBLES; l++) {
            if bit(view.drawn, l) && bit(inside, l) {
                settled = false;
            }
        }
        if settled {
            return CellSample(true, cell_exit(ray, inv, c, t), vec3<f32>(0.0));
        }
    }
    return CellSample(false, 0.0, exact(p));
}

fn is_in(v: f32) -> bool {
    return v >= ISO;
}

// Tracer::refine: the crossing of `layer`'s iso-value in [ta, tb] for a
// ray on side `inside` at ta, the field at tb being on the other side.
fn refine(ray: Ray, layer: u32, a: f32, b: f32, fb_in: f32, inside: bool) -> f32 {
    var ta = a;
    var tb = b;
    var fb = fb_in;
    var fa = exact(ray_at(ray, ta))[layer];
    if is_in(fa) != inside {
        // The field crossed already, before the samples showed it.
        return ta;
    }
    let floor_t = 1e-5 * view.spacing;
    for (var it = 0; it < 24; it++) {
        if tb - ta <= max(0.25 * view.pixel_angle * ta, floor_t) {
            break;
        }
        let tm = 0.5 * (ta + tb);
        let fm = exact(ray_at(ray, tm))[layer];
        if is_in(fm) == inside {
            ta = tm;
            fa = fm;
        } else {
            tb = tm;
            fb = fm;
        }
    }
    let denom = fa - fb;
    var s = 0.5;
    if abs(denom) > 1e-12 {
        s = clamp((fa - ISO) / denom, 0.0, 1.0);
    }
    return ta + (tb - ta) * s;
}

struct Hit {
    t: f32,
    point: vec3<f32>,
    normal: vec3<f32>,
}

// Tracer::hit: the outward normal −∇φ (FieldGrid::surfaces: exact, but
// for the body surface, from its lattice).
fn hit_at(ray: Ray, layer: u32, t: f32) -> Hit {
    let point = ray_at(ray, t);
    var l: Layers;
    if view.body_lattice != 0u {
        l = evaluate_with(point, false, true, lattice_value_gradient(point));
    } else {
        l = evaluate_with(point, false, false, zero_sample());
    }
    var g = l.bubbles.gradient;
    if layer == WATER {
        g = l.water.gradient;
    } else if layer == FOAM {
        g = l.foam.gradient;
    }
    let len = length(g);
    var normal = -ray.direction;
    if len > 0.0 && len < BIG {
        normal = -g / len;
    }
    return Hit(t, point, normal);
}

struct Trace {
    // 0 none, 1 water, 2 foam.
    surface: u32,
    opaque: Hit,
    bubble_count: u32,
    bubbles: array<Hit, 4>,
}

// Tracer::trace.
fn trace(ray: Ray) -> Trace {
    var out: Trace;
    out.surface = 0u;
    out.bubble_count = 0u;
    // FieldGrid::clip.
    let inv = recip(ray.direction);
    let a = (view.grid_min - ray.origin) * inv;
    let b = (view.grid_max - ray.origin) * inv;
    let near = min(a, b);
    let far = max(a, b);
    let t0 = max(max(max(near.x, near.y), near.z), 0.0);
    let t1 = min(min(far.x, far.y), far.z);
    if !(t0 < t1) || t1 >= BIG {
        return out;
    }
    let dt = 0.5 * view.spacing;
    var side = view.start_inside;
    var t = t0;
    var t_prev = t0;
    for (var steps = 0u; t < t1 && steps < 1000000u; steps++) {
        let t_next = min(t + dt, t1);
        let s = sample_at(ray, inv, t_next, side);
        if !s.skip {
            var opaque_surface = 0u;
            var opaque_layer = 0u;
            var opaque_t = BIG;
            for (var layer = WATER; layer <= BUBBLES; layer++) {
                if !bit(view.drawn, layer) {
                    continue;
                }
                let fb = s.values[layer];
                let inside = bit(side, layer);
                if is_in(fb) == inside {
                    continue;
                }
                let th = refine(ray, layer, t_prev, t_next, fb, inside);
                let entering = !inside;
                side = side ^ (1u << layer);
                var candidate = 0u;
                if layer == WATER {
                    candidate = 1u;
                } else if layer == FOAM && entering {
                    candidate = 2u;
                }
                if candidate != 0u {
                    if opaque_surface == 0u || th < opaque_t {
                        opaque_surface = candidate;
                        opaque_layer = layer;
                        opaque_t = th;
                    }
                } else if layer == BUBBLES && entering && out.bubble_count < MAX_BUBBLES {
                    out.bubbles[out.bubble_count] = hit_at(ray, BUBBLES, th);
                    out.bubble_count += 1u;
                }
            }
            if opaque_surface != 0u {
                out.surface = opaque_surface;
                out.opaque = hit_at(ray, opaque_layer, opaque_t);
                // Bubbles behind the opaque surface are hidden.
                var kept = 0u;
                for (var k = 0u; k < out.bubble_count; k++) {
                    if !(out.bubbles[k].t > opaque_t) {
                        out.bubbles[kept] = out.bubbles[k];
                        kept += 1u;
                    }
                }
                out.bubble_count = kept;
                break;
            }
        }
        t = t_next;
        t_prev = t_next;
        if s.skip && s.exit > t {
            t = s.exit;
            t_prev = s.exit;
        }
    }
    return out;
}

// ---------------------------------------------------------------- pattern

// pattern::AirSample.
struct AirSample {
    v_air: f32,
    // NONE when no particle is within reach.
    nearest_state: u32,
    air_distance: f32,
}

// AirIndex::sample: V_air,h, N_s and the distance to the nearest air at h.
fn air_sample(h: vec3<f32>) -> AirSample {
    var out = AirSample(0.0, NONE, BIG);
    if view.air_count == 0u {
        return out;
    }
    let r2 = view.air_reach * view.air_reach;
    let inv_r2 = 1.0 / r2;
    let w = view.pattern_weights;
    var v_air = 0.0;
    var best = BIG;
    var best_index = NONE;
    var best_state = NONE;
    var air_d2 = BIG;
    let cf = floor((h - view.air_origin) * view.air_inv_cell);
    let lo = clamp(cf - vec3<f32>(1.0), vec3<f32>(0.0), vec3<f32>(view.air_dims - vec3<u32>(1u)));
    let hi = clamp(cf + vec3<f32>(1.0), vec3<f32>(0.0), vec3<f32>(view.air_dims - vec3<u32>(1u)));
    if any(cf + vec3<f32>(1.0) < vec3<f32>(0.0)) || any(cf - vec3<f32>(1.0) > vec3<f32>(view.air_dims - vec3<u32>(1u))) {
        return out;
    }
    let l = vec3<u32>(lo);
    let u = vec3<u32>(hi);
    for (var z = l.z; z <= u.z; z++) {
        for (var y = l.y; y <= u.y; y++) {
            let row = (z * view.air_dims.y + y) * view.air_dims.x;
            let first = starts[view.air_starts_base + row + l.x];
            let last = starts[view.air_starts_base + row + u.x + 1u];
            for (var r = first; r < last; r++) {
                let p = points[view.air_base + r];
                let d = p.center - h;
                let d2 = dot(d, d);
                if d2 >= r2 {
                    continue;
                }
                let packed = starts[view.air_state_base + r];
                let state = packed & 7u;
                let index = packed >> 3u;
                let air = p.reach;
                var carries = state == STATE_CONCAVE;
                if state == STATE_BUBBLE {
                    carries = air > 0.0;
                }
                if carries {
                    let s = 1.0 - d2 * inv_r2;
                    v_air += air * s * s * s;
                    air_d2 = min(air_d2, d2);
                }
                let vertical = dot(d, view.pattern_up);
                var w_v = 1.0;
                if vertical > 0.0 {
                    w_v = w.y;
                }
                let ax = w.x * dot(d, view.pattern_e1);
                let av = w_v * vertical;
                let az = w.z * dot(d, view.pattern_e2);
                let a = ax * ax + av * av + az * az;
                // Ties go to the lower index, as on the CPU.
                if a < best || (a == best && index < best_index) {
                    best = a;
                    best_index = index;
                    best_state = state;
                }
            }
        }
    }
    out.v_air = v_air;
    out.nearest_state = best_state;
    if air_d2 < BIG {
        out.air_distance = sqrt(air_d2);
    }
    return out;
}

// Pattern::crest_weight.
fn crest_weight(distance: f32) -> f32 {
    let s = distance / max(view.crest_falloff, 1e-9);
    if view.hard_cutoff != 0u {
        return select(0.0, 1.0, s < 1.0);
    }
    if s >= 1.0 {
        return 0.0;
    }
    return 1.0 - s * s * (3.0 - 2.0 * s);
}

// Pattern::albedo (Eq. 15, 16).
fn pattern_albedo(sample: AirSample, point: vec3<f32>, normal: vec3<f32>) -> vec3<f32> {
    let facing_up = dot(normal, view.pattern_up) >= view.pattern_ce;
    let v2 = sample.v_air * sample.v_air;
    let v4 = v2 * v2;
    let crest = v4 * v4 > view.pattern_tolerance && facing_up;
    let wall = sample.v_air > view.pattern_tolerance && !facing_up;
    if sample.nearest_state == STATE_CONCAVE || crest {
        return mix(view.pattern_water, view.crest_colour, crest_weight(sample.air_distance));
    }
    if wall {
        let h_z = dot(point, view.band_axis);
        let bands = clamp(sample.v_air, 0.0, 1.0) * (cos(view.band_frequency * h_z) * 0.5 + 0.5);
        return mix(view.wall_a, view.wall_b, bands);
    }
    return view.pattern_water;
}

// ---------------------------------------------------------------- shading

// Style::shade: Blinn-Phong with ambient and optional toon bands.
fn shade(albedo: vec3<f32>, normal: vec3<f32>, lit_normal: vec3<f32>, to_eye: vec3<f32>) -> vec3<f32> {
    let n_l = dot(lit_normal, view.light);
    var diffuse = max(n_l, 0.0);
    var highlight = 0.0;
    if view.specular > 0.0 && n_l > 0.0 {
        let sum = view.light + to_eye;
        let len = length(sum);
        var h = vec3<f32>(0.0);
        if len > 0.0 {
            h = sum / len;
        }
        let c = max(dot(normal, h), 0.0);
        if c > 0.0 {
            highlight = pow(c, view.shininess);
        }
    }
    if view.toon_bands == 1u {
        diffuse = 1.0;
        highlight = select(0.0, 1.0, highlight >= 0.5);
    } else if view.toon_bands > 1u {
        let b = f32(view.toon_bands);
        diffuse = min(floor(diffuse * b), b - 1.0) / (b - 1.0);
        highlight = select(0.0, 1.0, highlight >= 0.5);
    }
    let light = view.ambient + (1.0 - view.ambient) * diffuse;
    return albedo * light + vec3<f32>(view.specular * highlight);
}

// cpu3d::over: `colour` with coverage `alpha` over premultiplied `dst`.
fn over3(dst: vec4<f32>, colour: vec3<f32>, alpha: f32) -> vec4<f32> {
    let a = clamp(alpha, 0.0, 1.0);
    return vec4<f32>(colour * a + dst.xyz * (1.0 - a), a + dst.w * (1.0 - a));
}

fn facing(n: vec3<f32>, to_eye: vec3<f32>) -> vec3<f32> {
    if dot(n, to_eye) < 0.0 {
        return -n;
    }
    return n;
}

// cpu3d::shade_trace.
fn shade_trace(tr: Trace, ray: Ray) -> Shaded {
    let to_eye = -ray.direction;
    let bg = view.background;
    var out = Shaded(vec4<f32>(bg.xyz * bg.w, bg.w), BIG, 0u);
    if tr.surface != 0u {
        let hit = tr.opaque;
        let n = facing(hit.normal, to_eye);
        var albedo = view.foam;
        var lit = n;
        if tr.surface == 1u {
            albedo = view.water;
            if view.pattern != 0u {
                albedo = pattern_albedo(air_sample(hit.point), hit.point, hit.normal);
            }
            // From under water the light comes through the surface.
            if view.under_water != 0u {
                lit = hit.normal;
            }
        }
        out.colour = vec4<f32>(shade(albedo, n, lit, to_eye), 1.0);
        out.depth = hit.t;
        out.surface = tr.surface;
    }
    // Bubbles back to front, each more opaque towards its rim.
    for (var k = tr.bubble_count; k > 0u; k--) {
        let hit = tr.bubbles[k - 1u];
        let n = facing(hit.normal, to_eye);
        let r = 1.0 - abs(dot(n, to_eye));
        let rim = r * r * r;
        let alpha = view.bubble_opacity + (1.0 - view.bubble_opacity) * rim;
        out.colour = over3(out.colour, shade(view.bubble, n, n, to_eye), alpha);
    }
    return out;
}

@compute @workgroup_size(8, 8, 1)
fn trace_samples(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= view.samples_x || id.y >= view.samples_y {
        return;
    }
    let ray = camera_ray((f32(id.x) + 0.5) * view.inv_aa - 0.5, (f32(id.y) + 0.5) * view.inv_aa - 0.5);
    samples[id.y * view.samples_x + id.x] = store(shade_trace(trace(ray), ray));
}

// ---------------------------------------------------------------- finish

// cpu3d::outline's jump between neighbouring samples: the surface of the
// nearer one, 0 for none.
fn jump(a: SampleOut, b: SampleOut) -> u32 {
    if a.surface == 0u && b.surface == 0u {
        return 0u;
    }
    var near = b;
    if a.depth <= b.depth {
        near = a;
    }
    let differs = a.surface != b.surface
        || abs(a.depth - b.depth) > max(view.depth_jump, 6.0 * view.pixel_angle * near.depth);
    return select(0u, near.surface, differs);
}

// cpu3d::outline for one sample: the line colour over it, by the distance
// to the nearest jump within half the line width.
fn outlined(colour: vec4<f32>, x: u32, y: u32) -> vec4<f32> {
    let w = view.samples_x;
    let h = view.samples_y;
    let reach = u32(ceil(view.half_width + 0.5));
    let x0 = select(0u, x - reach, x >= reach);
    let y0 = select(0u, y - reach, y >= reach);
    let x1 = min(x + reach, w - 1u);
    let y1 = min(y + reach, h - 1u);
    var best_d = BIG;
    var best_s = 0u;
    for (var qy = y0; qy <= y1; qy++) {
        for (var qx = x0; qx <= x1; qx++) {
            let i = qy * w + qx;
            let here = samples_in[i];
            if qx + 1u < w {
                let s = jump(here, samples_in[i + 1u]);
                if s != 0u {
                    let dx = f32(qx) + 0.5 - f32(x);
                    let dy = f32(qy) - f32(y);
                    let d = sqrt(dx * dx + dy * dy);
                    if d < best_d || (d == best_d && s < best_s) {
                        best_d = d;
                        best_s = s;
                    }
                }
            }
            if qy + 1u < h {
                let s = jump(here, samples_in[i + w]);
                if s != 0u {
                    let dx = f32(qx) - f32(x);
                    let dy = f32(qy) + 0.5 - f32(y);
                    let d = sqrt(dx * dx + dy * dy);
                    if d < best_d || (d == best_d && s < best_s) {
                        best_d = d;
                        best_s = s;
                    }
                }
            }
        }
    }
    if best_s == 0u {
        return colour;
    }
    let coverage = clamp(view.half_width + 0.5 - best_d, 0.0, 1.0);
    if coverage <= 0.0 {
        return colour;
    }
    var line = view.foam_line;
    if best_s == 1u {
        line = view.water_line;
    }
    return over3(colour, line.xyz, coverage * line.w);
}

@compute @workgroup_size(8, 8, 1)
fn finish(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= view.width || id.y >= view.height {
        return;
    }
    let aa = view.aa;
    var sum = vec4<f32>(0.0);
    for (var sy = 0u; sy < aa; sy++) {
        for (var sx = 0u; sx < aa; sx++) {
            let x = id.x * aa + sx;
            let y = id.y * aa + sy;
            var c = colour_of(samples_in[y * view.samples_x + x]);
            if view.silhouettes != 0u && view.half_width > 0.0 {
                c = outlined(c, x, y);
            }
            sum += c;
        }
    }
    let weight = 1.0 / f32(aa * aa);
    let a = sum.w * weight;
    var rgb = vec3<u32>(0u);
    if a > 0.0 {
        let c = sum.xyz * weight / a;
        rgb = vec3<u32>(to_srgb8(c.x), to_srgb8(c.y), to_srgb8(c.z));
    }
    let alpha = u32(clamp(a, 0.0, 1.0) * 255.0 + 0.5);
    if frame.premultiply != 0u {
        rgb = premultiplied(rgb, alpha);
    }
    pixels[id.y * view.width + id.x] = rgb.x | (rgb.y << 8u) | (rgb.z << 16u) | (alpha << 24u);
}
