namespace Clumsy.Dashboard;

/// <summary>One row of a queue (or one step of an order) on the page.</summary>
/// <param name="Index">Its index.</param>
/// <param name="Name">Its name.</param>
/// <param name="State">Its state (<c>Waiting</c>, <c>Running</c>, <c>Done</c>, <c>Failed</c>, <c>Skipped</c>, …).</param>
/// <param name="Actions">The states of its actions, in order.</param>
/// <param name="Error">Its exception's message, or why it was skipped; null if none.</param>
public sealed record DashboardRow(int Index, string Name, string State, IReadOnlyList<string> Actions, string? Error);
