// A "Copy" button beside every element marked data-copy (completion codes, sign-in and study links), so nobody has
// to select a long token by hand. navigator.clipboard needs a secure context; elsewhere the text is selected and
// copied the old way.
(function () {
  "use strict";
  function copyText(text) {
    if (navigator.clipboard && window.isSecureContext) return navigator.clipboard.writeText(text);
    const area = document.createElement("textarea");
    area.value = text;
    area.setAttribute("readonly", "");
    area.style.position = "fixed";
    area.style.opacity = "0";
    document.body.appendChild(area);
    area.select();
    const ok = document.execCommand("copy");
    area.remove();
    return ok ? Promise.resolve() : Promise.reject(new Error("copy refused"));
  }
  function addButton(el) {
    if (el.dataset.copyReady) return;
    el.dataset.copyReady = "1";
    const b = document.createElement("button");
    b.type = "button";
    b.className = "copy link";
    b.textContent = "Copy";
    b.setAttribute("aria-label", "Copy to the clipboard");
    b.addEventListener("click", () => {
      copyText(el.textContent.trim()).then(() => { b.textContent = "Copied"; },
                                           () => { b.textContent = "Select and copy"; });
      setTimeout(() => { b.textContent = "Copy"; }, 2000);
    });
    el.insertAdjacentElement("afterend", b);
  }
  function scan() { document.querySelectorAll("[data-copy]").forEach(addButton); }
  window.addCopyButtons = scan;
  if (document.readyState === "loading") document.addEventListener("DOMContentLoaded", scan); else scan();
})();
