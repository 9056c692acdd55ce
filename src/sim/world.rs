//! Building and stepping a rapier world holding one body (DESIGN.md §6).

use super::body::{ContactShape, FaceSwitch, SimBody};
use crate::error::Result;
use glam::{DQuat, DVec3};
use rapier3d_f64::dynamics::{
    CoefficientCombineRule, FrictionModel, IntegrationParameters, RigidBody, RigidBodyBuilder, RigidBodyHandle,
};
use rapier3d_f64::geometry::{ColliderBuilder, ColliderHandle, SharedShape};
use rapier3d_f64::math::Pose;
use rapier3d_f64::pipeline::PhysicsWorld;

/// Parameters of a simulation world, SI units.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SimParams {
    /// Fixed time step (s) (default: `1/1000`; see `sim` module docs for the convergence check).
    pub dt: f64,
    /// Gravitational acceleration along −z (m/s²) (default: `9.81`).
    pub gravity: f64,
    /// Coulomb friction coefficient between body and ground (default: `0.6`).
    pub friction: f64,
    /// Restitution between body and ground (default: `0`, a printed part does not bounce much).
    pub restitution: f64,
    /// Shape used for contact (default: [`ContactShape::Hull`]).
    pub contact: ContactShape,
    /// rapier's solver iterations per step (default: `8`).
    pub solver_iterations: usize,
    /// rapier's length unit (m) that scales its contact tolerances: prediction distance
    /// `0.02 · length_unit` (default: `0.02`, i.e. a 0.4 mm prediction distance for prints of a few cm).
    pub length_unit: f64,
}

impl Default for SimParams {
    fn default() -> Self {
        SimParams {
            dt: 1.0 / 1000.0,
            gravity: crate::units::G,
            friction: 0.6,
            restitution: 0.0,
            contact: ContactShape::Hull,
            solver_iterations: 8,
            length_unit: 0.02,
        }
    }
}

/// A rapier world with one dynamic body, optionally over a ground plane z = 0.
pub struct World {
    physics: PhysicsWorld,
    handle: RigidBodyHandle,
    /// For [`ContactShape::Hull`]: the rule, the polyhedron and large-face mesh colliders,
    /// and which one is enabled (`Some(true)`: the mesh).
    switch: Option<(FaceSwitch, ColliderHandle, ColliderHandle, Option<bool>)>,
    /// Simulated time (s).
    pub time: f64,
}

/// A rigid pose: rotation, then translation (body frame to world, metres).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyPose {
    pub rotation: DQuat,
    pub translation: DVec3,
}

impl BodyPose {
    pub const IDENTITY: BodyPose = BodyPose { rotation: DQuat::IDENTITY, translation: DVec3::ZERO };

    /// Maps a body-frame point to the world.
    pub fn apply(&self, p: DVec3) -> DVec3 {
        self.rotation * p + self.translation
    }

    /// This pose followed by a rotation `r` about the world point `pivot`.
    pub fn rotated_about(&self, r: DQuat, pivot: DVec3) -> BodyPose {
        BodyPose { rotation: (r * self.rotation).normalize(), translation: r * (self.translation - pivot) + pivot }
    }

    /// This pose moved by `d` (m).
    pub fn translated(&self, d: DVec3) -> BodyPose {
        BodyPose { rotation: self.rotation, translation: self.translation + d }
    }

    fn to_rapier(self) -> Pose {
        Pose::from_parts(self.translation, self.rotation)
    }
}

/// Initial state of the body.
#[derive(Clone, Copy, Debug)]
pub struct InitialState {
    pub pose: BodyPose,
    /// Linear velocity of the centre of mass (m/s).
    pub linvel: DVec3,
    /// Angular velocity (rad/s), world frame.
    pub angvel: DVec3,
}

impl InitialState {
    pub fn at_rest(pose: BodyPose) -> InitialState {
        InitialState { pose, linvel: DVec3::ZERO, angvel: DVec3::ZERO }
    }
}

impl World {
    /// A world with `body` in `state`, over the ground plane z = 0 when `ground` is true
    /// (then the body gets its contact shape; with no ground it gets no collider at all).
    /// The body's mass properties are `body.mass`, set explicitly: its collider has zero
    /// density and contributes nothing.
    pub fn new(body: &SimBody, state: InitialState, ground: bool, params: &SimParams) -> Result<World> {
        let mut physics = PhysicsWorld {
            gravity: DVec3::new(0.0, 0.0, -params.gravity),
            integration_parameters: IntegrationParameters {
                dt: params.dt,
                num_solver_iterations: params.solver_iterations,
                length_unit: params.length_unit,
                // Coulomb: one friction constraint per contact point and no "twist" constraint,
                // which would brake a top spinning on its point.
                friction_model: FrictionModel::Coulomb,
                normalized_max_linear_velocity: f64::MAX,
                ..IntegrationParameters::default()
            },
            ..PhysicsWorld::default()
        };
        let rb = RigidBodyBuilder::dynamic()
            .pose(state.pose.to_rapier())
            .linvel(state.linvel)
            .angvel(state.angvel)
            .additional_mass_properties(body.mass.to_rapier())
            .can_sleep(false)
            .allow_fast_rotation(true)
            .gyroscopic_forces_enabled(true);
        let handle = physics.insert_body(rb);
        let mut switch = None;
        if ground {
            let parts = body.contact_parts(params.contact)?;
            let mut handles = Vec::new();
            for (shape, _) in parts.shapes {
                let collider = ColliderBuilder::new(shape)
                    .density(0.0)
                    .friction(params.friction)
                    .friction_combine_rule(CoefficientCombineRule::Average)
                    .restitution(params.restitution)
                    .restitution_combine_rule(CoefficientCombineRule::Average);
                handles.push(physics.colliders.insert_with_parent(collider, handle, &mut physics.bodies));
            }
            if let Some(rule) = parts.switch {
                switch = Some((rule, handles[0], handles[1], None));
            }
            // Every contact shape meets the ground as a half-space, whose contact normal is the
            // plane's. (A mesh laid on a box instead gets normals from the box-triangle
            // separating axes, tilted triangle normals and edge-edge axes among them: their
            // sideways push set a top on a faceted tip into its fast precession, 47 rad/s
            // against the 4-6 rad/s of the same top on the polyhedron or on a half-space.)
            physics.colliders.insert(
                ColliderBuilder::new(SharedShape::halfspace(DVec3::Z))
                    .friction(params.friction)
                    .friction_combine_rule(CoefficientCombineRule::Average)
                    .restitution(params.restitution)
                    .restitution_combine_rule(CoefficientCombineRule::Average),
            );
        }
        let mut world = World { physics, handle, switch, time: 0.0 };
        world.update_contact_shape();
        // Mass properties are computed at insertion; make sure the body reports them now.
        let b = &mut world.physics.bodies[handle];
        b.recompute_mass_properties_from_colliders(&world.physics.colliders);
        Ok(world)
    }

    /// Enables the polyhedron or the large-face mesh for the current pose.
    fn update_contact_shape(&mut self) {
        let r = self.physics.bodies[self.handle].position().rotation;
        if let Some((rule, poly, mesh, current)) = &mut self.switch {
            let use_mesh = rule.use_mesh(r);
            if *current != Some(use_mesh) {
                if let Some(c) = self.physics.colliders.get_mut(*poly) {
                    c.set_enabled(!use_mesh);
                }
                if let Some(c) = self.physics.colliders.get_mut(*mesh) {
                    c.set_enabled(use_mesh);
                }
                *current = Some(use_mesh);
            }
        }
    }

    /// Advances one fixed step.
    pub fn step(&mut self) {
        self.update_contact_shape();
        self.physics.step();
        self.time += self.physics.integration_parameters.dt;
    }

    /// The time step (s).
    pub fn dt(&self) -> f64 {
        self.physics.integration_parameters.dt
    }

    pub fn body(&self) -> &RigidBody {
        &self.physics.bodies[self.handle]
    }

    pub fn body_mut(&mut self) -> &mut RigidBody {
        &mut self.physics.bodies[self.handle]
    }

    /// Current pose of the body frame.
    pub fn pose(&self) -> BodyPose {
        let p = self.body().position();
        BodyPose { rotation: p.rotation, translation: p.translation }
    }

    /// World centre of mass (m).
    pub fn com(&self) -> DVec3 {
        self.body().center_of_mass()
    }

    /// Tilt (rad): angle between the body's z axis and the world's z axis.
    pub fn tilt(&self) -> f64 {
        tilt_of(self.pose().rotation)
    }
}

/// Angle (rad) between the z axis rotated by `r` and the world z axis.
pub fn tilt_of(r: DQuat) -> f64 {
    (r * DVec3::Z).z.clamp(-1.0, 1.0).acos()
}
