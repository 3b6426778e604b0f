// MathJax 3 settings of the kit's pages (lecture site and feedback), read before MathJax
// loads: the math delimiters of Jupyter's markdown, AMS equation numbers, no menu (it
// would fetch its accessibility modules on demand) and nothing else loaded at run time.
window.MathJax = {
  tex: {
    inlineMath: [["$", "$"], ["\\(", "\\)"]],
    displayMath: [["$$", "$$"], ["\\[", "\\]"]],
    processEscapes: true,
    processEnvironments: true,
    tags: "ams",
  },
  svg: { fontCache: "global" },
  options: { enableMenu: false },
};
