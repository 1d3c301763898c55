namespace Clumsy.Dashboard;

/// <summary>A command from the page and its result.</summary>
/// <param name="Command">The command.</param>
/// <param name="Result">What it did.</param>
/// <param name="Sequence">Which command of the server's this was (1, 2, …).</param>
internal sealed record CommandRecord(string Command, DashboardCommandResult Result, long Sequence);
