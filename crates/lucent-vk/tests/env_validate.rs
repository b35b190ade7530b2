//! `LUCENT_VALIDATE=1` forces validation on. Alone in its test binary because it sets the
//! process environment.

mod common;

#[test]
fn env_var_forces_validation() {
    std::env::set_var("LUCENT_VALIDATE", "1");
    let ctx = lucent_vk::Context::new(&lucent_vk::ContextConfig::default()).expect("context");
    std::env::remove_var("LUCENT_VALIDATE");
    assert!(ctx.validation_enabled());
    common::finish(ctx);
}
