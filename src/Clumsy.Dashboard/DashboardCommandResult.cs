namespace Clumsy.Dashboard;

/// <summary>What a command did.</summary>
/// <param name="Accepted">Whether it was carried out.</param>
/// <param name="Message">What the page shows.</param>
public sealed record DashboardCommandResult(bool Accepted, string Message);
