using System.Diagnostics.CodeAnalysis;

// The seed's names (stopped_reason, stopToken, conf, basicSpeed, vCmd, srcX, distThres, queueInfo, …)
// are the public contract users' existing code is written against; docs/ARCHITECTURE.md, "Names and units", keeps them verbatim.
[assembly: SuppressMessage("Naming", "CA1707:Identifiers should not contain underscores", Justification = "Seed contract names (stopped_reason) are kept verbatim.")]

// Public API tracking (PublicAPI.*.txt) came after these constructors shipped; changing them to satisfy the
// optional-parameter rules would itself be the breaking change the rules guard against. New API follows the rules.
[assembly: SuppressMessage("ApiDesign", "RS0026:Do not add multiple public overloads with optional parameters", Justification = "Shipped before API tracking; changing it would break callers.", Scope = "member", Target = "~M:ClumsyCore.SimpleAgvInterface.#ctor(ClumsyCore.PilotBase,Microsoft.Extensions.Logging.ILogger)")]
[assembly: SuppressMessage("ApiDesign", "RS0026:Do not add multiple public overloads with optional parameters", Justification = "Shipped before API tracking; changing it would break callers.", Scope = "member", Target = "~M:ClumsyCore.SimpleAgvInterface.#ctor(ClumsyCore.DriveClock,Microsoft.Extensions.Logging.ILogger)")]
[assembly: SuppressMessage("ApiDesign", "RS0027:API with optional parameter(s) should have the most parameters amongst its public overloads", Justification = "Shipped before API tracking; changing it would break callers.", Scope = "member", Target = "~M:ClumsyCore.DriveStoppedException.#ctor(System.String,ClumsyCore.StopReason,System.String,System.Exception)")]
