using System.Diagnostics.CodeAnalysis;

// The seed's names (stopped_reason, stopToken, conf, basicSpeed, vCmd, srcX, distThres, queueInfo, …)
// are the public contract users' existing code is written against; docs/ARCHITECTURE.md, "Names and units", keeps them verbatim.
[assembly: SuppressMessage("Naming", "CA1707:Identifiers should not contain underscores", Justification = "Seed contract names (stopped_reason) are kept verbatim.")]
