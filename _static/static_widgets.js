/* The ipywidgets of the static book, which runs without a kernel.
 *
 * In the HTML pages a control can only act through a jslink, which the widget JavaScript runs
 * in the browser. Before that JavaScript renders the widgets (on window "load"), this script:
 *   - disables, in the embedded widget state, every control that no jslink connects (an
 *     `interact`, a Train button, ...) and puts a one-line notice above its widget;
 *   - gives MathJax 3 the one MathJax 2 call, Hub.Queue, with which the widgets typeset their
 *     labels.
 */
(function () {
  "use strict";

  const STATE = 'script[type="application/vnd.jupyter.widget-state+json"]';
  const VIEW = 'script[type="application/vnd.jupyter.widget-view+json"]';
  const LINKS = new Set(["LinkModel", "DirectionalLinkModel"]);
  const REFERENCE = /^IPY_MODEL_(\w+)$/;

  // The ids of the models that a state value refers to ("IPY_MODEL_<id>" strings, at any depth).
  function references(value, ids) {
    if (typeof value === "string") {
      const match = REFERENCE.exec(value);
      if (match) ids.push(match[1]);
    } else if (value && typeof value === "object") {
      Object.values(value).forEach((item) => references(item, ids));
    }
    return ids;
  }

  // The enabled controls (models with a `disabled` trait) of the widget tree under `root`
  // that no link connects.
  function unlinkedControls(models, linked, root) {
    const seen = new Set();
    const todo = [root];
    const controls = [];
    while (todo.length) {
      const id = todo.pop();
      if (seen.has(id) || !(id in models)) continue;
      seen.add(id);
      const state = models[id].state;
      if ("disabled" in state && !state.disabled && !linked.has(id)) controls.push(id);
      todo.push(...references(state, []));
    }
    return controls;
  }

  function notice() {
    const note = document.createElement("p");
    note.className = "memrl-kernel-only";
    note.setAttribute("role", "note");
    note.innerHTML = "Needs a running kernel — <code>make lab</code>. In this static page the " +
      "controls below are off: run the notebook to use them.";
    return note;
  }

  function markKernelOnly(stateScript) {
    const data = JSON.parse(stateScript.textContent);
    const models = data.state;
    const linked = new Set();
    for (const model of Object.values(models)) {
      if (LINKS.has(model.model_name)) {
        references([model.state.source, model.state.target], []).forEach((id) => linked.add(id));
      }
    }
    let changed = false;
    for (const view of document.querySelectorAll(VIEW)) {
      const controls = unlinkedControls(models, linked, JSON.parse(view.textContent).model_id);
      if (!controls.length) continue;
      controls.forEach((id) => { models[id].state.disabled = true; });
      view.parentElement.insertBefore(notice(), view);
      changed = true;
    }
    if (changed) stateScript.textContent = JSON.stringify(data);
  }

  function mathjax2Queue() {
    const mathjax = window.MathJax;
    if (!mathjax || !mathjax.startup || mathjax.Hub) return;
    // Hub.Queue(["Typeset", MathJax.Hub, element]): typeset that element once MathJax is ready.
    mathjax.Hub = {
      Queue: (command) => mathjax.startup.promise.then(() => mathjax.typesetPromise([command[2]])),
    };
  }

  document.addEventListener("DOMContentLoaded", () => {
    document.querySelectorAll(STATE).forEach(markKernelOnly);
    mathjax2Queue();
  });
})();
