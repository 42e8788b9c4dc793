// The GPU 2D renderer, compiled after `fields.wgsl`: one invocation per
// pixel evaluates the layers (`evaluate`) and shades them as
// `render::cpu2d::render_2d` does. The CPU path is the reference; every
// function has a Rust twin of the same name.

const STREAK_CUTOFF: f32 = 3.0;

// fields::streak::StreakSource.
struct StreakSource {
    center: vec3<f32>,
    air: f32,
    axis: vec3<f32>,
    inv_radius: f32,
    stretch: f32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}
@group(0) @binding(7) var<storage, read> streaks: array<StreakSource>;
// RGBA8 (sRGB, straight alpha), one u32 a pixel, rows top to bottom.
@group(0) @binding(8) var<storage, read_write> pixels: array<u32>;

// ---------------------------------------------------------------- streak

// streak::StreakSource::evaluate.
fn streak_evaluate(s: StreakSource, q: vec3<f32>) -> f32 {
    let offset = q - s.center;
    let along = dot(s.axis, offset);
    let metric = offset + s.axis * (along * (1.0 / max(s.stretch, 1.0) - 1.0));
    let eps = length(metric) * s.inv_radius;
    if eps >= STREAK_CUTOFF {
        return 0.0;
    }
    return s.air * (3.0 / PI) * exp(-(eps * eps * eps));
}

// The streak source i's value at q (the hook `evaluate` calls).
fn streak_at(i: u32, q: vec3<f32>) -> f32 {
    return streak_evaluate(streaks[i], q);
}

// ---------------------------------------------------------------- shading

// cpu2d::first_order_distance: (1, (φ − 0.5) / |∇φ| in pixels), or (0, 0)
// where the layer is absent.
fn first_order_distance(sample: Sample) -> vec2<f32> {
    if sample.value == 0.0 && all(sample.gradient == vec3<f32>(0.0)) {
        return vec2<f32>(0.0);
    }
    let g = length(sample.gradient) * frame.pixel;
    var distance: f32;
    if g > 1e-9 {
        distance = (sample.value - ISO) / g;
    } else if sample.value >= ISO {
        distance = BIG;
    } else {
        distance = -BIG;
    }
    return vec2<f32>(1.0, distance);
}

// cpu2d::LAYER_SAMPLES: layer k (water, bubbles, foam) of `layers`.
fn layer_sample(layers: Layers, k: u32) -> Sample {
    if k == 0u {
        return layers.water;
    }
    if k == 1u {
        return layers.bubbles;
    }
    return layers.foam;
}

// cpu2d::iso_distance: the first-order distance, refined within `near`
// pixels of the line by a second step from the point it points at (or
// interpolated between the two where that step overshoots past `q`; no
// line inside where two steps do not bring the field halfway to 0.5).
fn iso_distance(q: vec3<f32>, sample: Sample, k: u32, near: f32) -> vec2<f32> {
    let first = first_order_distance(sample);
    let d = first.y;
    if first.x == 0.0 || !(abs(d) < near) {
        return first;
    }
    let n = sample.gradient / length(sample.gradient);
    let at = q - n * (d * frame.pixel);
    let there = layer_sample(evaluate_with(at, false, false, zero_sample()), k);
    let more = first_order_distance(there);
    if more.x == 0.0 {
        return first;
    }
    let refined = d + more.y;
    if (d > 0.0 && refined < 0.0) || (d < 0.0 && refined > 0.0) {
        // The second step overshot past `q`: the crossing interpolated.
        let t = (sample.value - ISO) / (sample.value - there.value);
        return vec2<f32>(1.0, d * t);
    }
    if d > 0.0 && more.y > 0.0 && refined < near {
        // The first step fell short: a line only where the field has come
        // at least halfway to the iso-value at the point now pointed at.
        let beyond = layer_sample(evaluate_with(q - n * (refined * frame.pixel), false, false, zero_sample()), k);
        if beyond.value - ISO > 0.5 * (sample.value - ISO) {
            return vec2<f32>(1.0, near);
        }
    }
    return vec2<f32>(1.0, refined);
}

// cpu2d::coverage: (fill, line) from the signed distance in pixels.
fn coverage(distance: vec2<f32>) -> vec2<f32> {
    if distance.x == 0.0 {
        return vec2<f32>(0.0);
    }
    let fill = clamp(distance.y + 0.5, 0.0, 1.0);
    var line = 0.0;
    if frame.half_width > 0.0 {
        line = clamp(frame.half_width + 0.5 - abs(distance.y), 0.0, 1.0);
    }
    return vec2<f32>(fill, line);
}

// cpu2d::over: a colour with coverage `alpha` over premultiplied `dst`.
fn over(dst: vec4<f32>, colour: vec4<f32>, alpha: f32) -> vec4<f32> {
    let a = clamp(colour.w * alpha, 0.0, 1.0);
    if a <= 0.0 {
        return dst;
    }
    return vec4<f32>(colour.xyz * a + dst.xyz * (1.0 - a), a + dst.w * (1.0 - a));
}

// cpu2d::layer_coverages for layer k, composited over `dst`.
fn layer(
    dst: vec4<f32>,
    q: vec3<f32>,
    layers: Layers,
    k: u32,
    fill: vec4<f32>,
    line: vec4<f32>,
) -> vec4<f32> {
    let c = coverage(iso_distance(q, layer_sample(layers, k), k, frame.half_width + 0.5));
    return over(over(dst, fill, c.x), line, c.y);
}

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= frame.width || id.y >= frame.height {
        return;
    }
    // View2D::world: the centre of the pixel, row 0 at the top.
    let u = (f32(id.x) + 0.5) / f32(frame.width);
    let v = (f32(id.y) + 0.5) / f32(frame.height);
    let q = vec3<f32>(
        frame.view_min.x + u * (frame.view_max.x - frame.view_min.x),
        frame.view_max.y - v * (frame.view_max.y - frame.view_min.y),
        0.0,
    );
    let layers = evaluate(q);
    // Premultiplied linear RGBA, starting from the background.
    var dst = over(vec4<f32>(0.0), frame.background, 1.0);
    let streak_alpha = clamp(frame.streak_strength * layers.streak, 0.0, frame.streak_opacity);
    if frame.streak_over == 0u {
        dst = over(dst, frame.streak_color, streak_alpha);
    }
    dst = layer(dst, q, layers, 0u, frame.water_fill, frame.water_line);
    dst = layer(dst, q, layers, 1u, frame.bubble_fill, frame.bubble_line);
    dst = layer(dst, q, layers, 2u, frame.foam_fill, frame.foam_line);
    if frame.streak_over != 0u {
        dst = over(dst, frame.streak_color, streak_alpha);
    }
    let a = dst.w;
    var rgb = vec3<u32>(0u);
    if a > 0.0 {
        rgb = vec3<u32>(to_srgb8(dst.x / a), to_srgb8(dst.y / a), to_srgb8(dst.z / a));
    }
    let alpha = min(u32(a * 255.0 + 0.5), 255u);
    if frame.premultiply != 0u {
        rgb = premultiplied(rgb, alpha);
    }
    pixels[id.y * frame.width + id.x] = rgb.x | (rgb.y << 8u) | (rgb.z << 16u) | (alpha << 24u);
}
