//! The paper's Figure 1, live: plant, exosystem, the sporadic sampler (dashed: nothing passes
//! between samples), the hybrid observer, the internal model and the stabilizer, drawn with
//! the egui painter. Each block shows its signal at the time cursor for the animated path,
//! the sampler flashes when that path is sampled, and clicking a block selects it (the app
//! then puts its matrices in front and says what it does).

use egui::{Align2, Color32, FontId, Pos2, Rect, Sense, Stroke, StrokeKind, pos2, vec2};

use super::commands::Command;
use super::diagram::{Block, Signals};
use super::format::short;

const BLOCK: Color32 = Color32::from_rgb(235, 242, 252);
const BLOCK_SELECTED: Color32 = Color32::from_rgb(255, 236, 190);
const FLASH: Color32 = Color32::from_rgb(60, 190, 80);

fn value(v: Option<f64>) -> String {
    v.map_or("—".into(), short)
}

/// Draws the diagram in a rectangle as wide as the panel; returns its rectangle.
pub fn diagram_ui(
    ui: &mut egui::Ui,
    signals: &Signals,
    selected: Option<Block>,
    commands: &mut Vec<Command>,
) -> Rect {
    let width = ui.available_width().max(280.0);
    let height = (width * 0.24).clamp(150.0, 210.0);
    let (rect, _) = ui.allocate_exact_size(vec2(width, height), Sense::hover());
    let painter = ui.painter_at(rect);
    let visuals = ui.visuals().clone();
    let text = visuals.text_color();
    let stroke = Stroke::new(1.5, text);
    let at = |x: f32, y: f32| {
        pos2(
            rect.left() + x * rect.width(),
            rect.top() + y * rect.height(),
        )
    };
    let bw = 0.2;
    let bh = 0.3;
    let boxes: [(Block, Pos2); 6] = [
        (Block::Exosystem, at(0.12, 0.2)),
        (Block::Plant, at(0.42, 0.2)),
        (Block::Sampler, at(0.86, 0.2)),
        (Block::Observer, at(0.86, 0.75)),
        (Block::InternalModel, at(0.55, 0.75)),
        (Block::Stabilizer, at(0.22, 0.75)),
    ];
    let size = vec2(bw * rect.width(), bh * rect.height());
    let rect_of = |b: Block| {
        boxes
            .iter()
            .find(|(x, _)| *x == b)
            .map_or(Rect::NOTHING, |(_, c)| Rect::from_center_size(*c, size))
    };
    let small = FontId::proportional((rect.height() * 0.065).clamp(9.0, 13.0));
    let big = FontId::proportional((rect.height() * 0.075).clamp(10.0, 14.0));
    let arrow = |from: Pos2, to: Pos2, label: &str, dashed: bool| {
        if dashed {
            painter.add(egui::Shape::dashed_line(&[from, to], stroke, 5.0, 4.0));
        } else {
            painter.line_segment([from, to], stroke);
        }
        let dir = (to - from).normalized();
        let n = vec2(-dir.y, dir.x);
        let tip = to;
        painter.add(egui::Shape::convex_polygon(
            vec![tip, tip - dir * 8.0 + n * 4.0, tip - dir * 8.0 - n * 4.0],
            text,
            Stroke::NONE,
        ));
        if !label.is_empty() {
            let mid = from + (to - from) * 0.5;
            painter.text(
                mid + n * -9.0,
                Align2::CENTER_CENTER,
                label,
                small.clone(),
                text,
            );
        }
    };
    // The summing junction e_p = y_p − y_w.
    let sum = at(0.66, 0.2);
    let r = (rect.height() * 0.07).clamp(7.0, 12.0);
    painter.circle_stroke(sum, r, stroke);
    painter.text(sum, Align2::CENTER_CENTER, "−", small.clone(), text);
    let ex = rect_of(Block::Exosystem);
    let pl = rect_of(Block::Plant);
    let sa = rect_of(Block::Sampler);
    let ob = rect_of(Block::Observer);
    let im = rect_of(Block::InternalModel);
    let st = rect_of(Block::Stabilizer);
    arrow(ex.right_center(), pl.left_center(), "w", false);
    // y_w from the exosystem over the plant into the junction.
    let top = rect.top() + 6.0;
    painter.line_segment([ex.center_top(), pos2(ex.center().x, top)], stroke);
    painter.line_segment([pos2(ex.center().x, top), pos2(sum.x, top)], stroke);
    arrow(pos2(sum.x, top), sum - vec2(0.0, r), "", false);
    painter.text(
        pos2((ex.center().x + sum.x) / 2.0, top + 8.0),
        Align2::CENTER_CENTER,
        format!("y_w = {}", value(signals.y_w)),
        small.clone(),
        text,
    );
    arrow(pl.right_center(), sum - vec2(r, 0.0), "y_p", false);
    arrow(sum + vec2(r, 0.0), sa.left_center(), "e_p", false);
    arrow(sa.center_bottom(), ob.center_top(), "e_p(t_k)", true);
    arrow(ob.left_center(), im.right_center(), "ê_p", false);
    arrow(im.left_center(), st.right_center(), "u_G", false);
    // u from the stabilizer up into the plant.
    let corner = pos2(
        st.left().min(rect.left() + 8.0).max(rect.left() + 4.0),
        st.center().y,
    );
    painter.line_segment([st.left_center(), corner], stroke);
    let up = pos2(corner.x, pl.bottom() + 10.0);
    painter.line_segment([corner, up], stroke);
    painter.line_segment([up, pos2(pl.center().x, up.y)], stroke);
    arrow(pos2(pl.center().x, up.y), pl.center_bottom(), "", false);
    painter.text(
        pos2(corner.x + 6.0, (up.y + corner.y) / 2.0),
        Align2::LEFT_CENTER,
        format!("u = {}", value(signals.u)),
        small.clone(),
        text,
    );

    for (block, _) in boxes {
        let b = rect_of(block);
        let reading = match block {
            Block::Exosystem => format!("y_w = {}", value(signals.y_w)),
            Block::Plant => format!("y_p = {}", value(signals.y_p)),
            Block::Sampler => match signals.last_sample {
                Some((t, e)) => format!("t_k = {} s: {}", short(t), short(e)),
                None => "no sample yet".into(),
            },
            Block::Observer => format!("ê_p = {}", value(signals.e_p_hat)),
            Block::InternalModel => format!("in: ê_p = {}", value(signals.e_p_hat)),
            Block::Stabilizer => format!("u = {}", value(signals.u)),
        };
        let id = ui.scope_id().with(("block", block.name()));
        let response = ui.interact(b, id, Sense::click());
        response.widget_info(|| {
            egui::WidgetInfo::labeled(
                egui::Role::Button,
                true,
                format!("block {}: {reading}", block.name()),
            )
        });
        let response = response.on_hover_text(format!(
            "{} — {} (click to select its matrices)",
            block.name(),
            block.explanation()
        ));
        if response.clicked() {
            commands.push(Command::SelectBlock(block));
        }
        let flashing = block == Block::Sampler && signals.flash;
        let fill = if flashing {
            FLASH
        } else if selected == Some(block) {
            BLOCK_SELECTED
        } else if visuals.dark_mode {
            Color32::from_rgb(40, 50, 66)
        } else {
            BLOCK
        };
        painter.rect_filled(b, 4.0, fill);
        if block == Block::Sampler {
            let c = [
                b.left_top(),
                b.right_top(),
                b.right_bottom(),
                b.left_bottom(),
                b.left_top(),
            ];
            painter.add(egui::Shape::dashed_line(&c, stroke, 6.0, 4.0));
        } else {
            painter.rect_stroke(b, 4.0, stroke, StrokeKind::Inside);
        }
        let dark = if flashing { Color32::BLACK } else { text };
        let room = b.width() - 6.0;
        let lines = [
            (-0.28, block.name().to_string(), &big),
            (0.0, block.equation().to_string(), &small),
            (0.28, reading, &small),
        ];
        for (dy, line, font) in lines {
            fitted_text(
                &painter,
                b.center() + vec2(0.0, b.height() * dy),
                line,
                font,
                dark,
                room,
            );
        }
    }
    painter.text(
        sum + vec2(0.0, r + 9.0),
        Align2::CENTER_CENTER,
        format!("e_p = {}", value(signals.e_p)),
        small,
        text,
    );
    rect
}

/// Centred text that stays inside its box: a smaller font when it is too wide (on a phone
/// the equations are wider than the blocks), down to 70 %, else not at all; the hover text
/// has it in full.
fn fitted_text(
    painter: &egui::Painter,
    center: Pos2,
    text: String,
    font: &FontId,
    color: Color32,
    room: f32,
) {
    let mut font = font.clone();
    let full = font.size;
    let mut galley = painter.layout_no_wrap(text.clone(), font.clone(), color);
    while galley.size().x > room && font.size > 0.7 * full {
        font.size = (font.size * 0.9).max(0.7 * full);
        galley = painter.layout_no_wrap(text.clone(), font.clone(), color);
    }
    // Still too wide (a phone in portrait): left out rather than drawn over the box's edge.
    if galley.size().x > room {
        return;
    }
    let pos = center - galley.size() / 2.0;
    painter.galley(pos, galley, color);
}
