//! Window-system events as [`Input`]: the one form scripts use too, so both take the same
//! path through egui.

use egui::{Key, Modifiers};
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::keyboard::{Key as WKey, NamedKey};

use crate::input::{Button, Input};
use crate::script;

/// The inputs `event` stands for (`ppp`: physical pixels per logical pixel; `ctrl`: Ctrl is
/// held, so typed characters are shortcuts, not text). None: an event the window ignores.
pub(crate) fn translate(event: &WindowEvent, ppp: f32, ctrl: bool) -> Option<Vec<Input>> {
    let one = |i: Input| Some(vec![i]);
    match event {
        WindowEvent::CloseRequested => one(Input::Close),
        WindowEvent::Resized(s) => one(Input::Resize(s.width, s.height)),
        WindowEvent::CursorMoved { position, .. } => one(Input::MouseMove(
            position.x as f32 / ppp,
            position.y as f32 / ppp,
        )),
        WindowEvent::CursorLeft { .. } => one(Input::PointerGone),
        WindowEvent::MouseInput { state, button, .. } => {
            let b = match button {
                MouseButton::Left => Button::Left,
                MouseButton::Right => Button::Right,
                MouseButton::Middle => Button::Middle,
                _ => return None,
            };
            one(Input::MouseButton(b, *state == ElementState::Pressed))
        }
        WindowEvent::MouseWheel { delta, .. } => one(Input::Scroll(match delta {
            MouseScrollDelta::LineDelta(_, y) => *y,
            MouseScrollDelta::PixelDelta(p) => p.y as f32 / 40.0,
        })),
        WindowEvent::ModifiersChanged(m) => {
            let s = m.state();
            one(Input::Modifiers(Modifiers {
                alt: s.alt_key(),
                ctrl: s.control_key(),
                shift: s.shift_key(),
                mac_cmd: false,
                command: s.control_key(),
            }))
        }
        WindowEvent::KeyboardInput { event, .. } => {
            let pressed = event.state == ElementState::Pressed;
            let mut out = Vec::new();
            if let Some(key) = map_key(&event.logical_key) {
                out.push(Input::Key { key, pressed });
            }
            let text = event
                .text
                .as_ref()
                .filter(|t| pressed && !ctrl && !t.chars().any(char::is_control));
            if let Some(t) = text {
                out.push(Input::Text(t.to_string()));
            }
            Some(out)
        }
        WindowEvent::DroppedFile(p) => one(Input::DropFile(p.clone())),
        _ => None,
    }
}

fn map_key(key: &WKey) -> Option<Key> {
    match key {
        WKey::Named(n) => Some(match n {
            NamedKey::Enter => Key::Enter,
            NamedKey::Escape => Key::Escape,
            NamedKey::Tab => Key::Tab,
            NamedKey::Backspace => Key::Backspace,
            NamedKey::Delete => Key::Delete,
            NamedKey::ArrowLeft => Key::ArrowLeft,
            NamedKey::ArrowRight => Key::ArrowRight,
            NamedKey::ArrowUp => Key::ArrowUp,
            NamedKey::ArrowDown => Key::ArrowDown,
            NamedKey::Home => Key::Home,
            NamedKey::End => Key::End,
            NamedKey::Space => Key::Space,
            _ => return None,
        }),
        WKey::Character(s) => script::key(s.as_str()),
        _ => None,
    }
}
