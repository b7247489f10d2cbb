//! The identifiers a generated system uses for its state, parameters and module.

use crate::names::{Scope, snake_case};
use nhpid_model::Model;

/// Names shared by the struct, its methods and the `System` impl.
pub struct SystemNames {
    /// The spec's system name, the struct's name.
    pub type_name: String,
    /// The module holding the generated items (`unicycle`).
    pub module: String,
    /// One local per configuration slot (`x`, `theta`, `q01`).
    pub config_locals: Vec<String>,
    /// Frame velocity locals (`dx`, `w0`).
    pub frame: Vec<String>,
    /// Struct fields of the spec's parameters (`m`, `j0`), in declaration order.
    pub param_fields: Vec<String>,
    /// The spec's parameter names (`m`, `J0`).
    pub param_names: Vec<String>,
    /// Locals of the actuator commands (`u_tau_r`), one per `input` item.
    pub inputs: Vec<String>,
}

impl SystemNames {
    pub fn new(model: &Model) -> SystemNames {
        let sys = &model.system;
        let mut config_locals = Vec::new();
        let mut scope = Scope::new(crate::block::RESERVED);
        for f in &sys.factors {
            let base = snake_case(&f.name);
            // one local per slot of the kind: `x`, `q01`, `p_theta`
            for slot in f.kind.desc().slots() {
                config_locals.push(scope.claim(&format!("{base}{}", slot.local)));
            }
        }
        let frame = sys
            .frame_names()
            .iter()
            .map(|v| scope.claim(&snake_case(v)))
            .collect();
        let inputs = sys
            .inputs
            .iter()
            .map(|i| scope.claim(&format!("u_{}", snake_case(&i.name))))
            .collect();
        let mut fields = Scope::new(&["kp", "kd", "ki", "disturbance"]);
        let param_fields = sys
            .params
            .iter()
            .map(|p| fields.claim(&snake_case(&p.name)))
            .collect();
        SystemNames {
            type_name: sys.name.clone(),
            module: snake_case(&sys.name),
            config_locals,
            frame,
            param_fields,
            param_names: sys.params.iter().map(|p| p.name.clone()).collect(),
            inputs,
        }
    }
}

impl SystemNames {
    /// The names `set_param` knows (the spec's parameters, then the gains) with the struct
    /// field each one reads (`self.j`, `self.kp`), in that order.
    pub fn settable(&self) -> (Vec<String>, Vec<proc_macro2::TokenStream>) {
        let gains = ["kp", "kd", "ki"];
        let names = self
            .param_names
            .iter()
            .cloned()
            .chain(gains.map(String::from))
            .collect();
        let fields = self
            .param_fields
            .iter()
            .map(String::as_str)
            .chain(gains)
            .map(|f| {
                let f = crate::expr::ident(f);
                quote::quote!(self.#f)
            })
            .collect();
        (names, fields)
    }
}
