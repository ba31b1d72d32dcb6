/* MathJax 2 for the docs site, served from the site itself (assets/mathjax, copied from the
   jupyter-server-mathjax package by tools/docs_hooks.py): nothing is loaded from another host.
   Typesets the \( \) and \[ \] of pymdownx.arithmatex (generic mode) with the HTML-CSS
   output and the STIX web fonts that ship with it. */
window.MathJax = {
  config: ["TeX-AMS-MML_HTMLorMML-full.js"],
  tex2jax: {
    inlineMath: [["\\(", "\\)"]],
    displayMath: [["\\[", "\\]"]],
    processEscapes: true,
    ignoreClass: ".*",
    processClass: "arithmatex"
  },
  "HTML-CSS": {
    availableFonts: ["STIX-Web"],
    preferredFont: "STIX-Web",
    webFont: "STIX-Web",
    imageFont: null
  },
  showMathMenu: false,
  messageStyle: "none"
};
