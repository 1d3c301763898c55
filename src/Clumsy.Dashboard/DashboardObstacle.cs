namespace Clumsy.Dashboard;

/// <summary>An obstacle on the map.</summary>
/// <param name="Name">Its name.</param>
/// <param name="X">Centre X, mm.</param>
/// <param name="Y">Centre Y, mm.</param>
/// <param name="Radius">Radius, mm.</param>
/// <param name="Present">Whether it is in the world now (an absent one is drawn faint).</param>
/// <param name="Times">When it is there (<c>from 12 s to 20 s</c>), or null if always.</param>
public sealed record DashboardObstacle(string Name, double X, double Y, double Radius, bool Present, string? Times);
