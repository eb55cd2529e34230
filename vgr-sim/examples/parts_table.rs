//! Prints the parts library: name, extent, height, gray, class, area and
//! compactness: `cargo run -p vgr-sim --example parts_table`.

use vgr_sim::LibraryPart;

fn main() {
    println!(
        "| part | extent x × y (mm) | height (mm) | gray | class | accept | area (mm²) | compactness |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for lp in LibraryPart::ALL {
        let p = lp.part();
        let (w, d) = p.outline().extent();
        println!(
            "| {} | {:.0} × {:.0} | {:.0} | {} | {:?} | {} | {:.0} | {:.3} |",
            p.name(),
            w,
            d,
            p.height(),
            p.gray(),
            p.class(),
            p.intact(),
            p.outline().area(),
            p.outline().compactness()
        );
    }
}
