// Renders the arithmatex (generic mode) math of every page with the vendored KaTeX:
// inline math arrives as \( ... \), display math as \[ ... \].
document$.subscribe(({ body }) => {
  renderMathInElement(body, {
    delimiters: [
      { left: "\\(", right: "\\)", display: false },
      { left: "\\[", right: "\\]", display: true },
    ],
    throwOnError: false,
  });
});
