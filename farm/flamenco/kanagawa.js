// Flamenco 3 job type: a kanagawa render on the farm.
//
// Put this file in the `scripts` folder next to the Flamenco Manager
// (restart it) and submit "Kanagawa Render" jobs from its web interface
// or API. A job is one task that computes the visual state of every frame
// once (`kanagawa state`), then one task per chunk of frames that renders
// them from it (`kanagawa render --state ... --frames A..B`), each after the
// state task. Chunks rendered this way are byte for byte the frames of one
// whole run. Paths must be the same on every worker (shared storage, or
// Flamenco's two-way variables).

const JOB_TYPE = {
  label: "Kanagawa Render",
  description: "Stylized liquid frames from a particle simulation, rendered in chunks",
  settings: [
    { key: "kanagawa", type: "string", default: "kanagawa", required: true,
      description: "The kanagawa executable on the workers" },
    { key: "input", type: "string", subtype: "file_path", required: true,
      description: "The simulation: a folder, a file pattern or a file" },
    { key: "preset", type: "string", default: "wave-2d", required: true,
      description: "A shipped preset name or a preset file" },
    { key: "frames", type: "string", required: true,
      description: "Frame numbers to render: 1-250 (or 1..250)" },
    { key: "chunk_size", type: "int32", default: 10, propargs: { min: 1, max: 10000 },
      description: "Frames per render task" },
    { key: "size", type: "string", default: "1280x720",
      description: "Image size, WxH" },
    { key: "render_output_path", type: "string", subtype: "dir_path", required: true,
      description: "Folder for frame_NNNN.png" },
    { key: "state_file", type: "string", subtype: "file_path", required: false,
      description: "Where the visual state goes (default: kanagawa.state in the output folder)" },
    { key: "extra_args", type: "string", default: "",
      description: "More arguments for every command, e.g. --set water_fill=#204080" },
  ],
};

// "1-250", "1..250" or "7" -> [first, last].
function kanagawaFrameRange(text) {
  const m = String(text).trim().match(/^(-?\d+)\s*(?:-|\.\.=?)\s*(-?\d+)$/);
  if (m) {
    const first = parseInt(m[1], 10);
    const last = parseInt(m[2], 10);
    if (first > last) {
      throw `Frames ${text}: the first frame is after the last`;
    }
    return [first, last];
  }
  if (/^-?\d+$/.test(String(text).trim())) {
    const n = parseInt(text, 10);
    return [n, n];
  }
  throw `Frames ${text}: expected a range such as 1-250`;
}

// Chunks of at most `size` frames as kanagawa --frames ranges ("A..B").
function kanagawaChunks(text, size) {
  const [first, last] = kanagawaFrameRange(text);
  const step = Math.max(1, Math.floor(size));
  const chunks = [];
  for (let a = first; a <= last; a += step) {
    chunks.push(`${a}..${Math.min(a + step - 1, last)}`);
  }
  return chunks;
}

function kanagawaSplitArgs(text) {
  return String(text || "").split(/\s+/).filter((a) => a.length > 0);
}

function compileJob(job) {
  const s = job.settings;
  const out = String(s.render_output_path).replace(/\/+$/, "");
  const state = s.state_file ? s.state_file : `${out}/kanagawa.state`;
  const extra = kanagawaSplitArgs(s.extra_args);
  const chunks = kanagawaChunks(s.frames, s.chunk_size);

  const stateTask = author.Task("visual-state", "misc");
  stateTask.addCommand(author.Command("exec", {
    exe: s.kanagawa,
    args: ["state", s.input, "--preset", s.preset, "--out", state, "--overwrite"].concat(extra),
  }));
  job.addTask(stateTask);

  for (const chunk of chunks) {
    const task = author.Task(`render-${chunk}`, "misc");
    task.addCommand(author.Command("exec", {
      exe: s.kanagawa,
      args: ["render", s.input, "--preset", s.preset, "--state", state,
        "--frames", chunk, "--size", s.size, "--out", out, "--overwrite"].concat(extra),
    }));
    task.addDependency(stateTask);
    job.addTask(task);
  }
}

// For tests outside Flamenco (Node): the job type's functions.
if (typeof module !== "undefined") {
  module.exports = { JOB_TYPE, compileJob, kanagawaChunks, kanagawaFrameRange };
}
