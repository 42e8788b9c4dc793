// Runs the Flamenco job type's compiler outside Flamenco, with a stand-in
// for Flamenco's `author` API, and prints the tasks it makes as JSON:
// node compile_job_test.js '{"settings": {...}}'
// (tests/farm.rs checks what it prints.)

const tasks = [];
global.author = {
  Task(name, type) {
    const task = { name, type, commands: [], dependencies: [] };
    task.addCommand = (c) => task.commands.push(c);
    task.addDependency = (t) => task.dependencies.push(t.name);
    return task;
  },
  Command(type, parameters) {
    return { type, parameters };
  },
};

const jobType = require("./kanagawa.js");
const job = JSON.parse(process.argv[2]);
job.addTask = (t) => tasks.push(t);
try {
  jobType.compileJob(job);
} catch (e) {
  console.log(JSON.stringify({ error: String(e) }));
  process.exit(0);
}
console.log(JSON.stringify({
  label: jobType.JOB_TYPE.label,
  settings: jobType.JOB_TYPE.settings.map((s) => s.key),
  tasks: tasks.map(({ name, type, commands, dependencies }) => ({ name, type, commands, dependencies })),
}));
