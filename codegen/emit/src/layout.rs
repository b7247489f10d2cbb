//! The identifiers a generated system uses for its state, parameters and module.

use crate::names::{Scope, snake_case};
use nhpid_model::Model;
use proc_macro2::TokenStream;
use quote::quote;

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
    /// The spec's parameter values when they are compiled in as constants
    /// (`option parameters = fixed;`), `None` when they are struct fields.
    pub fixed_params: Option<Vec<f64>>,
}

impl SystemNames {
    pub fn new(model: &Model) -> SystemNames {
        let sys = model.system();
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
            fixed_params: (sys.options.parameters == nhpid_spec::Parameters::Fixed)
                .then(|| sys.params.iter().map(|p| p.default.to_f64()).collect()),
        }
    }
}

impl SystemNames {
    /// Whether the spec's parameters are constants rather than struct fields.
    pub fn params_fixed(&self) -> bool {
        self.fixed_params.is_some()
    }

    /// The struct fields of the spec's parameters (none when they are fixed).
    pub fn param_struct_fields(&self) -> &[String] {
        if self.params_fixed() {
            &[]
        } else {
            &self.param_fields
        }
    }

    /// How generated code reads parameter `i`: its field (`self.m`) or its constant (`1.0`).
    pub fn param_value(&self, i: usize) -> TokenStream {
        match &self.fixed_params {
            Some(values) => crate::expr::float_lit(values[i]),
            None => {
                let f = crate::expr::ident(&self.param_fields[i]);
                quote!(self.#f)
            }
        }
    }

    /// The names `set_param` can change (the spec's parameters unless they are fixed, then the
    /// gains) with the struct field each one writes (`self.j`, `self.kp`), in that order.
    pub fn settable(&self) -> (Vec<String>, Vec<TokenStream>) {
        self.settable_in("self")
    }

    /// [`settable`](Self::settable) with the fields of `receiver` (`next.j`).
    pub fn settable_in(&self, receiver: &str) -> (Vec<String>, Vec<TokenStream>) {
        let receiver = crate::expr::ident(receiver);
        let gains = ["kp", "kd", "ki"];
        let params = self.param_struct_fields();
        let names = self.param_names[..params.len()]
            .iter()
            .cloned()
            .chain(gains.map(String::from))
            .collect();
        let fields = params
            .iter()
            .map(String::as_str)
            .chain(gains)
            .map(|f| {
                let f = crate::expr::ident(f);
                quote!(#receiver.#f)
            })
            .collect();
        (names, fields)
    }

    /// Every parameter name (the spec's, then the gains) with how its value is read: a field,
    /// or the constant of a fixed parameter.
    pub fn all_params(&self) -> (Vec<String>, Vec<TokenStream>) {
        let gains = ["kp", "kd", "ki"];
        let names = self
            .param_names
            .iter()
            .cloned()
            .chain(gains.map(String::from))
            .collect();
        let values = (0..self.param_names.len())
            .map(|i| self.param_value(i))
            .chain(gains.map(|g| {
                let f = crate::expr::ident(g);
                quote!(self.#f)
            }))
            .collect();
        (names, values)
    }

    /// The spec's parameter names when they are fixed (what `set_param` refuses), else none.
    pub fn fixed_names(&self) -> &[String] {
        if self.params_fixed() {
            &self.param_names
        } else {
            &[]
        }
    }

    /// What a generated struct declares for the spec's parameters and gains (the simulation
    /// module's and the controller's alike): one field per overridable parameter with its doc
    /// and default, and the gains' defaults.
    pub fn struct_parts(&self, sys: &nhpid_spec::System) -> StructParts {
        let fields: Vec<proc_macro2::Ident> = self
            .param_struct_fields()
            .iter()
            .map(|f| crate::expr::ident(f))
            .collect();
        let params = &sys.params[..fields.len()];
        let docs = params
            .iter()
            .map(|p| {
                let d = format!(
                    " Parameter `{}` (spec default `{}`).",
                    p.name,
                    p.default.to_f64()
                );
                quote!(#[doc = #d])
            })
            .collect();
        let defaults = params
            .iter()
            .map(|p| crate::expr::float_lit(p.default.to_f64()))
            .collect();
        let g = &sys.gains;
        let gains = [g.kp, g.kd, g.ki].map(|x| crate::expr::float_lit(x.to_f64()));
        StructParts {
            fields,
            docs,
            defaults,
            gains,
        }
    }
}

/// The doc lines that list each slot of `q` and `v` by index, name and frame (the `update` of a
/// controller and the `rhs` of a simulation module carry them).
pub fn slot_doc_lines(layout: &nhpid_spec::SlotLayout) -> Vec<String> {
    let mut lines = vec![
        "# Layout".to_string(),
        String::new(),
        "`q`, the configuration (`Q_NAMES`), and `v`, the frame velocities (`V_NAMES`; `z` has"
            .into(),
        "the same frame):".into(),
        String::new(),
    ];
    for (array, slots) in [("q", &layout.q), ("v", &layout.v)] {
        for (i, slot) in slots.iter().enumerate() {
            lines.push(format!(
                "- `{array}[{i}]` `{}`: {}",
                slot.name, slot.meaning
            ));
        }
    }
    lines
}

/// See [`SystemNames::struct_parts`].
pub struct StructParts {
    /// The parameters' fields (none when they are fixed).
    pub fields: Vec<proc_macro2::Ident>,
    /// A `#[doc]` per field.
    pub docs: Vec<TokenStream>,
    /// The spec's value per field.
    pub defaults: Vec<TokenStream>,
    /// The defaults of `kp`, `kd`, `ki`.
    pub gains: [TokenStream; 3],
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(option: &str) -> SystemNames {
        let src = format!(
            "system S {{ space x: R; param m = 2; metric diag(m); morse 0.5 * x^2; \
             gains kp = 1, kd = 1, ki = 0; {option} }}"
        );
        let sys = nhpid_spec::load(&src).unwrap().system;
        SystemNames::new(&Model::new(&sys, &Default::default()).unwrap())
    }

    #[test]
    fn overridable_parameters_are_fields() {
        let n = names("");
        assert!(!n.params_fixed());
        assert_eq!(n.param_value(0).to_string(), "self . m");
        assert_eq!(n.settable().0, ["m", "kp", "kd", "ki"]);
        assert!(n.fixed_names().is_empty());
    }

    #[test]
    fn fixed_parameters_are_constants() {
        let n = names("option parameters = fixed;");
        assert!(n.params_fixed());
        assert_eq!(n.param_value(0).to_string(), "2.0");
        assert_eq!(n.settable().0, ["kp", "kd", "ki"]);
        assert_eq!(n.all_params().0, ["m", "kp", "kd", "ki"]);
        assert_eq!(n.fixed_names(), ["m"]);
        let sys = nhpid_spec::load(
            "system S { space x: R; param m = 2; metric diag(m); morse 0.5 * x^2; \
             gains kp = 1, kd = 1, ki = 0; option parameters = fixed; }",
        )
        .unwrap()
        .system;
        assert!(n.struct_parts(&sys).fields.is_empty());
    }
}
