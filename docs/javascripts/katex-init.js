// Render the TeX that pymdownx.arithmatex (generic mode) leaves in the page: \( \) inline in
// <span class="arithmatex">, \[ \] display in <div class="arithmatex">. KaTeX is vendored
// under javascripts/katex/, so the math renders offline (and from file://) as well.
// Material's document$ fires on every page load, including its instant navigation.
document$.subscribe(() => {
  for (const element of document.querySelectorAll(".arithmatex")) {
    renderMathInElement(element, {
      delimiters: [
        { left: "\\(", right: "\\)", display: false },
        { left: "\\[", right: "\\]", display: true },
      ],
      throwOnError: false,
    });
  }
});
